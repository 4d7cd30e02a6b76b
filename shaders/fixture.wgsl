// The fixture pass (issue 37): one invocation per fixture contact
// candidate, between the contact and the particle passes, at the step's
// start positions. It writes each candidate's force and torque on its
// particle (`fixture_load`, which the particle pass adds through
// `fixture_start`) and keeps its shear history and energy books.
// CPU mirror: dem::fixture::Fixtures::apply.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> clock: array<u32>;
@group(0) @binding(2) var<storage, read> fixture_table: array<acc>;
// (particle, fixture); an unused slot has fixture = FIXTURE_NONE.
@group(0) @binding(3) var<storage, read> fixture_candidate: array<vec2<u32>>;
// Two words a candidate: the particle's reference centre less its
// fixture's start (x, y, z) and its radius; the gap there and the centre's
// distance from the axis, from the host's f64 (the gap is a small number:
// computed here from the distance it would cancel to ulp(0.075 m) in f32).
@group(0) @binding(4) var<storage, read> fixture_anchor: array<vec4<acc>>;
@group(0) @binding(5) var<storage, read> particle_springs: array<vec4<real>>;
@group(0) @binding(6) var<storage, read> displacement: array<acc>;
@group(0) @binding(7) var<storage, read> displacement_c: array<vec4<real>>;
@group(0) @binding(8) var<storage, read> velocity: array<vec4<real>>;
@group(0) @binding(9) var<storage, read> angular_velocity: array<vec2<real>>;
@group(0) @binding(10) var<storage, read_write> fixture_shear: array<vec4<acc>>;
// Two words a candidate: force, torque.
@group(0) @binding(11) var<storage, read_write> fixture_load: array<vec4<real>>;
// (work on the specimen, slip, dashpot, stored now) since the last read.
@group(0) @binding(12) var<storage, read_write> fixture_energy: array<vec4<acc>>;

const FIXTURE_NONE: u32 = 0xffffffffu;

fn fixture_row(k: u32) -> FixtureRow {
    let b = k * FIXTURE_WORDS;
    var f: FixtureRow;
    f.kind = u32(fixture_table[b]);
    f.radius = fixture_table[b + 1u];
    f.dir = vec2<acc>(fixture_table[b + 3u], fixture_table[b + 4u]);
    f.modulus = fixture_table[b + 5u];
    f.shear_ratio = fixture_table[b + 6u];
    f.friction = fixture_table[b + 7u];
    f.damping_ratio = fixture_table[b + 8u];
    f.start = vec2<acc>(fixture_table[b + 9u], fixture_table[b + 10u]);
    f.velocity = vec2<acc>(fixture_table[b + 11u], fixture_table[b + 12u]);
    f.ramp = fixture_table[b + 13u];
    f.cos_half = fixture_table[b + 14u];
    return f;
}

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = gid.x;
    if (c >= arrayLength(&fixture_candidate)) {
        return;
    }
    let cand = fixture_candidate[c];
    if (cand.y == FIXTURE_NONE) {
        return;
    }
    let p = cand.x;
    let f = fixture_row(cand.y);
    let dt = params.dt;
    let ramp = fixture_ramp(f, acc(clock[0]) * dt);
    let vf = vec3<acc>(f.velocity.x * ramp.x, 0.0, f.velocity.y * ramp.x);
    var u = vec3<acc>(displacement[3u * p], displacement[3u * p + 1u], displacement[3u * p + 2u]);
    if (SINGLE) {
        u -= vec3<acc>(displacement_c[p].xyz);
    }
    let a = fixture_anchor[2u * c];
    let reference = fixture_anchor[2u * c + 1u];
    let r = a.w;
    // The centre's move relative to the fixture since the reference (small)
    // and its place relative to the fixture's position now.
    let moved = vec2<acc>(u.x - f.velocity.x * ramp.y, u.z - f.velocity.y * ramp.y);
    let d = a.xz + moved;
    let g = fixture_gap_from(f, d, moved, a.xz, reference.x, reference.y);
    var shear = fixture_shear[c].xyz;
    var e = fixture_energy[c];
    if (!g.ok || g.gap >= 0.0) {
        fixture_shear[c] = vec4<acc>(0.0);
        fixture_load[2u * c] = vec4<real>(0.0);
        fixture_load[2u * c + 1u] = vec4<real>(0.0);
        fixture_energy[c] = vec4<acc>(e.xyz, 0.0);
        return;
    }
    let vw = velocity[p];
    var w = vec3<acc>(0.0);
    if (ROTATION) {
        w = vec3<acc>(acc(vw.w), vec2<acc>(angular_velocity[p]));
    }
    let mass = acc(1.0) / acc(particle_springs[p].x);
    let out = fixture_step(f, -g.gap, g.normal, r + 0.5 * g.gap, vec3<acc>(vw.xyz), w, r, mass, vf, dt, &shear);
    fixture_shear[c] = vec4<acc>(shear, 0.0);
    fixture_load[2u * c] = vec4<real>(vec3<real>(out.force), 0.0);
    fixture_load[2u * c + 1u] = vec4<real>(vec3<real>(out.torque), 0.0);
    e.x += dot(out.force, vf) * dt;
    e.y += out.slip;
    e.z += out.damped;
    e.w = out.stored;
    fixture_energy[c] = e;
}
