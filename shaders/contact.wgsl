// The contact pass: one invocation per contact. Geometry from the reference
// separation plus the displacements, increments from the relative velocity
// at the contact point (SPEC §2), the shear history rotated into the new
// plane, the contact law, and the force on i (and its moment arms) stored
// for the gather. CPU mirror: dem::cpu::contact_kernel. Its workgroup 0
// also sums the previous step's wall forces and advances the clock
// (common/wall_sum.wgsl), so a step is two dispatches: this and the
// particle pass.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> laws: array<LawRow>;
@group(0) @binding(2) var<storage, read> contact_pair: array<vec2<u32>>;
// Per contact (s, A_c); 1/s rides in reference_separation.w.
@group(0) @binding(3) var<storage, read> contact_geometry: array<vec2<real>>;
@group(0) @binding(4) var<storage, read> reference_separation: array<vec4<real>>;
// The displacements as the particle pass left them, rounded to `real` (at
// mixed precision a copy: the geometry is `real`, and the f64 words would
// double this gather's traffic).
@group(0) @binding(5) var<storage, read> displacement: array<vec4<real>>;
// (v, ω_x) and (ω_y, ω_z): see particle.wgsl.
@group(0) @binding(6) var<storage, read> velocity: array<vec4<real>>;
@group(0) @binding(7) var<storage, read> angular_velocity: array<vec2<real>>;
// K normal Kelvin displacements per contact, then 3·(K + 2) shear words
// per contact (F_s, the shear displacement, then each shear Kelvin
// vector): no unused lanes. The accumulating state is `acc` (f64 at mixed
// precision): (F_n, u_n) and those. The largest displacements reached and
// D, which only bound or read the damage, are `real`: 3 words per contact
// (max u_n, max |u_s|, D).
@group(0) @binding(8) var<storage, read_write> kelvin_normal: array<acc>;
@group(0) @binding(9) var<storage, read_write> shear_history: array<acc>;
@group(0) @binding(10) var<storage, read_write> contact_normal: array<vec2<acc>>;
@group(0) @binding(11) var<storage, read_write> contact_damage: array<real>;
@group(0) @binding(12) var<storage, read_write> contact_force: array<vec4<real>>;
@group(0) @binding(13) var<storage, read_write> contact_moment: array<vec4<real>>;
@group(0) @binding(14) var<storage, read_write> clock: array<u32>;
@group(0) @binding(15) var<storage, read> top: array<u32>;
@group(0) @binding(16) var<storage, read> bottom: array<u32>;
@group(0) @binding(17) var<storage, read> wall_part: array<vec2<real>>;
@group(0) @binding(18) var<storage, read_write> wall_force_ring: array<vec2<real>>;

fn load3(at: u32) -> vec3<acc> {
    return vec3<acc>(shear_history[at], shear_history[at + 1u], shear_history[at + 2u]);
}

fn store3(at: u32, v: vec3<acc>) {
    shear_history[at] = v.x;
    shear_history[at + 1u] = v.y;
    shear_history[at + 2u] = v.z;
}

@compute @workgroup_size(WG)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(workgroup_id) wid: vec3<u32>,
) {
    if (wid.x == 0u) {
        wall_sum(lid.x, true);
    }
    let c = gid.x;
    if (c >= params.n_contacts) {
        return;
    }
    let pl = contact_pair[c];
    let i = pl.x & PAIR_INDEX_MASK;
    let j = pl.y;
    let law = load_law((pl.x >> PAIR_LAW_SHIFT) & PAIR_LAW_MASK);
    let g = contact_geometry[c];
    let rs = reference_separation[c];
    // Separation from the reference one plus the displacements: no large
    // absolute coordinates in f32. The displacements carry the radii in .w
    // (a lane that would be unused).
    let ui = displacement[i];
    let uj = displacement[j];
    let d = rs.xyz + (uj.xyz - ui.xyz);
    let dist2 = dot(d, d);
    let dist = sqrt(dist2);
    let inv = 1.0 / dist;
    let n = d * inv;
    let vi = velocity[i];
    let vj = velocity[j];
    var vrel = vj.xyz - vi.xyz;
    var a_i: real = 0.0;
    var a_j: real = 0.0;
    if (ROTATION) {
        let ri = real(ui.w);
        let rj = real(uj.w);
        a_i = (dist2 + ri * ri - rj * rj) * 0.5 * inv;
        a_j = dist - a_i;
        let wi = cross(vec3<real>(vi.w, angular_velocity[i]), n);
        let wj = cross(vec3<real>(vj.w, angular_velocity[j]), n);
        vrel += -a_j * wj - a_i * wi;
    }
    let vn = dot(vrel, n);
    let dt = real(params.dt);
    // Load the state (kelvin_normal is a stub without Kelvin units).
    var kelvin_n = vec4<acc>(0.0);
    let kb = c * K;
    if (K > 0u) {
        kelvin_n.x = kelvin_normal[kb];
    }
    if (K > 1u) {
        kelvin_n.y = kelvin_normal[kb + 1u];
    }
    if (K > 2u) {
        kelvin_n.z = kelvin_normal[kb + 2u];
    }
    if (K > 3u) {
        kelvin_n.w = kelvin_normal[kb + 3u];
    }
    let nrm = contact_normal[c];
    let db = c * 3u;
    var st = unpack_contact_state(
        vec4<acc>(nrm.x, nrm.y, acc(contact_damage[db]), acc(contact_damage[db + 2u])),
        kelvin_n,
    );
    let shear = SHEAR && law.alpha > 0.0;
    var du_s = vec3<real>(0.0);
    if (SHEAR) {
        let base = c * 3u * (K + 2u);
        st.f_s = load3(base);
        st.sd = load3(base + 3u);
        for (var k = 0u; k < K; k++) {
            st.k_s[k] = load3(base + 6u + 3u * k);
        }
        st.max_shear = acc(contact_damage[db + 1u]);
        if (shear) {
            du_s = (vrel - vn * n) * dt;
            rotate_shear(&st, n);
        }
    }
    step_contact(law, &st, g.x, g.y, rs.w, vn * dt, du_s);
    // Store the state.
    contact_normal[c] = vec2<acc>(st.f_n, st.opening);
    contact_damage[db] = real(st.max_opening);
    contact_damage[db + 1u] = real(st.max_shear);
    contact_damage[db + 2u] = st.damage;
    let kv = packed_kelvin_n(st);
    if (K > 0u) {
        kelvin_normal[kb] = kv.x;
    }
    if (K > 1u) {
        kelvin_normal[kb + 1u] = kv.y;
    }
    if (K > 2u) {
        kelvin_normal[kb + 2u] = kv.z;
    }
    if (K > 3u) {
        kelvin_normal[kb + 3u] = kv.w;
    }
    var f = n * real(st.f_n);
    if (SHEAR) {
        let base = c * 3u * (K + 2u);
        store3(base, st.f_s);
        store3(base + 3u, st.sd);
        for (var k = 0u; k < K; k++) {
            store3(base + 6u + 3u * k, st.k_s[k]);
        }
        f += vec3<real>(st.f_s);
    }
    contact_force[c] = vec4<real>(f, a_i);
    if (ROTATION) {
        contact_moment[c] = vec4<real>(cross(n, f), a_j);
    }
}
