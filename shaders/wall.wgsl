// The wall pass, every step, one workgroup: the pull of the top plate and
// of the bottom plate on the specimen at the step's start (the load cell),
// summed in a fixed tree order (deterministic), into a history ring read
// back at sample steps. CPU mirror: CpuStepper::wall_forces.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> clock: array<u32>;
@group(0) @binding(2) var<storage, read> top: array<u32>;
@group(0) @binding(3) var<storage, read> bottom: array<u32>;
@group(0) @binding(4) var<storage, read> particle_springs: array<vec4<real>>;
@group(0) @binding(5) var<storage, read> displacement: array<vec4<real>>;
@group(0) @binding(6) var<storage, read_write> wall_force_ring: array<vec2<real>>;

const WALL_WG: u32 = 256u;
var<workgroup> part_top: array<real, WALL_WG>;
var<workgroup> part_bottom: array<real, WALL_WG>;

@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid: vec3<u32>) {
    let l = lid.x;
    let wall = params.velocity * real(clock[0]) * params.dt;
    var ft: real = 0.0;
    for (var k = l; k < params.n_top; k += WALL_WG) {
        let p = top[k];
        ft += particle_springs[p].w * (wall - displacement[p].z);
    }
    var fb: real = 0.0;
    for (var k = l; k < params.n_bottom; k += WALL_WG) {
        let p = bottom[k];
        fb += particle_springs[p].z * displacement[p].z;
    }
    part_top[l] = ft;
    part_bottom[l] = fb;
    workgroupBarrier();
    for (var s = WALL_WG / 2u; s > 0u; s >>= 1u) {
        if (l < s) {
            part_top[l] += part_top[l + s];
            part_bottom[l] += part_bottom[l + s];
        }
        workgroupBarrier();
    }
    if (l == 0u) {
        wall_force_ring[clock[0] % params.hist_len] = vec2<real>(part_top[0], part_bottom[0]);
    }
}
