// The particle pass: one invocation per particle. The sum of its contact
// forces in CSR order (deterministic), the glued wall springs, Cundall's
// local damping, then leapfrog: v += F/m·Δt, u += v·Δt (and ω likewise).
// The wall particles also leave their spring forces in `wall_part` for the
// next contact pass's wall sum (common/wall_sum.wgsl).
// CPU mirror: dem::cpu::particle_kernel.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> clock: array<u32>;
@group(0) @binding(2) var<storage, read> csr_start: array<u32>;
@group(0) @binding(3) var<storage, read> csr: array<u32>;
// The contact pass's records: the force on i and the base side's torque
// (see contact.wgsl), and the other side's arm ratio.
@group(0) @binding(4) var<storage, read> contact_force: array<real>;
@group(0) @binding(5) var<storage, read> contact_arm_ratio: array<real>;
@group(0) @binding(6) var<storage, read> particle_springs: array<vec4<real>>;
// 3 words a particle, `acc` (f64 at mixed precision).
@group(0) @binding(7) var<storage, read_write> displacement: array<acc>;
// The angular velocity rides in the velocity's unused lane: velocity holds
// (v, ω_x), angular_velocity (ω_y, ω_z) — 24 bytes a particle where two
// vec4 took 32, at both ends of every contact. Without rotation ω_x is 0
// and angular_velocity a stub.
@group(0) @binding(8) var<storage, read_write> velocity: array<vec4<real>>;
@group(0) @binding(9) var<storage, read_write> angular_velocity: array<vec2<real>>;
@group(0) @binding(10) var<storage, read_write> wall_part: array<vec2<real>>;
// f32 only (a stub at f64): the Kahan compensation of each displacement,
// kept across steps, so increments far below the displacement's ulp (the
// paper's rate moves a particle ~1e-10 m a step) do not drift it.
@group(0) @binding(11) var<storage, read_write> displacement_c: array<vec4<real>>;
// Mixed precision only (a stub otherwise): the displacements rounded to
// `real`, 3 words a particle, for the contact pass (its geometry is
// `real`; reading these instead of the f64 words halves its gather).
@group(0) @binding(12) var<storage, read_write> displacement_r: array<real>;
// With fixtures (stubs otherwise): each particle's fixture candidates,
// `fixture_start[p]..fixture_start[p + 1]` into the fixture pass's loads
// (force, torque: two words a candidate), in fixture order.
@group(0) @binding(13) var<storage, read> fixture_start: array<u32>;
@group(0) @binding(14) var<storage, read> fixture_load: array<vec4<real>>;

const SIDE_J: u32 = 0x80000000u;
const CSR_CONTACT: u32 = 0x3fffffffu;

fn damp(f: acc, v: real, alpha: acc) -> acc {
    if (v > 0.0) {
        return f - alpha * abs(f);
    } else if (v < 0.0) {
        return f + alpha * abs(f);
    }
    return f;
}

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = gid.x;
    if (p >= params.n_particles) {
        return;
    }
    // The gather sums in `acc` (f64 at mixed precision: the contact forces
    // nearly cancel on a particle at rest, and f32 sums would leave their
    // rounding in the resultant).
    var f = vec3<acc>(0.0);
    var t = vec3<acc>(0.0);
    for (var e = csr_start[p]; e < csr_start[p + 1u]; e++) {
        let entry = csr[e];
        let c = entry & CSR_CONTACT;
        let b = c * force_words();
        let o = vec3<acc>(vec3<real>(contact_force[b], contact_force[b + 1u], contact_force[b + 2u]));
        if ((entry & SIDE_J) != 0u) {
            f -= o;
        } else {
            f += o;
        }
        if (ROTATION) {
            var m = vec3<real>(contact_force[b + 3u], contact_force[b + 4u], contact_force[b + 5u]);
            if ((entry & CSR_ARM_RATIO) != 0u) {
                m *= contact_arm_ratio[c];
            }
            t += vec3<acc>(m);
        }
    }
    let b = particle_springs[p];
    let dt = real(params.dt);
    let wall = params.velocity * acc(clock[0]) * params.dt;
    var u = vec3<acc>(displacement[3u * p], displacement[3u * p + 1u], displacement[3u * p + 2u]);
    // The plates' pull at the step's start: the load cell's terms (the
    // stretch wall − u_z in `acc`: it is a small difference of two
    // displacements).
    let wall_top = acc(b.w) * (wall - u.z);
    let wall_bottom = acc(b.z) * u.z;
    f.z += -wall_bottom + wall_top;
    if (b.z != 0.0 || b.w != 0.0) {
        wall_part[p] = vec2<real>(real(wall_top), real(wall_bottom));
    }
    if (FIXTURES) {
        // The fixtures' push and friction (none off the candidates).
        for (var c = fixture_start[p]; c < fixture_start[p + 1u]; c++) {
            f += vec3<acc>(fixture_load[2u * c].xyz);
            t += vec3<acc>(fixture_load[2u * c + 1u].xyz);
        }
    }
    let vw = velocity[p];
    var v = vw.xyz;
    let alpha = params.damping;
    if (DAMPING) {
        f = vec3<acc>(damp(f.x, v.x, alpha), damp(f.y, v.y, alpha), damp(f.z, v.z, alpha));
    }
    v += vec3<real>(f) * b.x * dt;
    if (SINGLE) {
        let c = vec3<acc>(displacement_c[p].xyz);
        let y = vec3<acc>(v * dt) - c;
        let t = u + y;
        displacement_c[p] = vec4<real>(vec3<real>((t - u) - y), 0.0);
        u = t;
    } else {
        u += vec3<acc>(v * dt);
    }
    displacement[3u * p] = u.x;
    displacement[3u * p + 1u] = u.y;
    displacement[3u * p + 2u] = u.z;
    if (MIXED) {
        displacement_r[3u * p] = real(u.x);
        displacement_r[3u * p + 1u] = real(u.y);
        displacement_r[3u * p + 2u] = real(u.z);
    }
    var w_x: real = 0.0;
    if (ROTATION) {
        var w = vec3<real>(vw.w, angular_velocity[p]);
        if (DAMPING) {
            t = vec3<acc>(damp(t.x, w.x, alpha), damp(t.y, w.y, alpha), damp(t.z, w.z, alpha));
        }
        w += vec3<real>(t) * b.y * dt;
        angular_velocity[p] = w.yz;
        w_x = w.x;
    }
    velocity[p] = vec4<real>(v, w_x);
}
