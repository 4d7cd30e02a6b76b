// The wall pass, once per submit after its last step: that step's wall
// forces (common/wall_sum.wgsl), the clock left as it is. Every other
// step's are summed by the next step's contact pass.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> clock: array<u32>;
@group(0) @binding(2) var<storage, read> top: array<u32>;
@group(0) @binding(3) var<storage, read> bottom: array<u32>;
@group(0) @binding(4) var<storage, read> wall_part: array<vec2<real>>;
@group(0) @binding(5) var<storage, read_write> wall_force_ring: array<vec2<real>>;

@compute @workgroup_size(WG)
fn main(@builtin(local_invocation_id) lid: vec3<u32>) {
    wall_sum(lid.x, false);
}
