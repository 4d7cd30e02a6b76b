// The contact pass: one invocation per contact. Geometry from the reference
// separation plus the displacements, increments from the relative velocity
// at the contact point (SPEC §2), the shear history (2-D components in the
// contact's tangent basis) carried into the new plane by the CPU's rotation
// map, the contact law, and the gather record (the force on i, the base
// side's torque, the other side's arm ratio) stored. CPU mirror: dem::cpu::contact_kernel. Its workgroup 0
// also sums the previous step's wall forces and advances the clock
// (common/wall_sum.wgsl), so a step is two dispatches: this and the
// particle pass.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> laws: array<LawRow>;
@group(0) @binding(2) var<storage, read> contact_pair: array<vec2<u32>>;
// Per contact (s, A_c); 1/s rides in reference_separation.w.
// Per contact (s, A_c); 1/s is one division in the pass.
@group(0) @binding(3) var<storage, read> contact_geometry: array<vec2<real>>;
// Per contact the reference separation x_j − x_i and, in .w, r_i² − r_j²
// (the contact point's term: the gather then needs no radii).
@group(0) @binding(4) var<storage, read> reference_separation: array<vec4<real>>;
// The displacements as the particle pass left them, 3 words a particle,
// rounded to `real` (at mixed precision a copy: the geometry is `real`, and
// the f64 words would double this gather's traffic).
@group(0) @binding(5) var<storage, read> displacement: array<real>;
// (v, ω_x) and (ω_y, ω_z): see particle.wgsl.
@group(0) @binding(6) var<storage, read> velocity: array<vec4<real>>;
@group(0) @binding(7) var<storage, read> angular_velocity: array<vec2<real>>;
// K normal Kelvin displacements per contact, then 2·(K + 2) shear words
// per contact (F_s, the shear displacement, then each shear Kelvin vector,
// each as its two components in the contact's tangent basis): no unused
// lanes. The accumulating state is `acc` (f64 at mixed precision): (F_n,
// u_n) and those. The largest displacements reached, which only bound or
// read the damage, are `real`: 2 words per contact (max u_n with the
// broken mark, max |u_s|; see BROKEN_MARK). D is not stored: the softening
// law derives it from them (law/bilinear.wgsl), every other law's is 0 or,
// broken, 1.
@group(0) @binding(8) var<storage, read_write> kelvin_normal: array<acc>;
@group(0) @binding(9) var<storage, read_write> shear_history: array<acc>;
@group(0) @binding(10) var<storage, read_write> contact_normal: array<vec2<acc>>;
@group(0) @binding(11) var<storage, read_write> contact_damage: array<real>;
// The gather's record per contact: the force on i, then (with rotation)
// the torque on the record's base side (i, or j with PAIR_BASE_J: the
// longer arm); the other side's torque is the base's times its arm ratio
// a_other/a_base, in contact_arm_ratio. 6 + 1 words where (F, a_i) and
// (n × F, a_j) took 8, and one side reads 6 of them.
@group(0) @binding(12) var<storage, read_write> contact_force: array<real>;
@group(0) @binding(13) var<storage, read_write> contact_arm_ratio: array<real>;
@group(0) @binding(14) var<storage, read_write> clock: array<u32>;
@group(0) @binding(15) var<storage, read> top: array<u32>;
@group(0) @binding(16) var<storage, read> bottom: array<u32>;
@group(0) @binding(17) var<storage, read> wall_part: array<vec2<real>>;
@group(0) @binding(18) var<storage, read_write> wall_force_ring: array<vec2<real>>;

// A shear vector in the tangent basis: (t1, t2, 0) components, so the
// law's vector code (rotation-invariant: sums, dots, lengths) runs on it
// unchanged.
fn load2(at: u32) -> vec3<acc> {
    return vec3<acc>(shear_history[at], shear_history[at + 1u], 0.0);
}

fn store2(at: u32, v: vec3<acc>) {
    shear_history[at] = v.x;
    shear_history[at + 1u] = v.y;
}

fn load_displacement(p: u32) -> vec3<real> {
    return vec3<real>(displacement[3u * p], displacement[3u * p + 1u], displacement[3u * p + 2u]);
}

// The tangent basis of the plane with unit normal n from world axis `axis`
// (host twin: gpu::layout::tangent_basis): t1 the axis projected into the
// plane, t2 = n × t1. Also returns e·n and 1/√(1 − (e·n)²).
struct Basis {
    t1: vec3<real>,
    t2: vec3<real>,
    en: real,
    inv_c: real,
}

fn tangent_basis(n: vec3<real>, axis: u32) -> Basis {
    var e = vec3<real>(0.0);
    e[axis] = 1.0;
    let en = n[axis];
    let inv_c = inverseSqrt(1.0 - en * en);
    let t1 = (e - en * n) * inv_c;
    return Basis(t1, cross(n, t1), en, inv_c);
}

// The CPU rotates each shear vector into the new plane (SPEC §2): it
// removes the component along the new normal n' and restores the length.
// Here the vectors are components in the tangent basis of the last step's
// normal n₀, and the same map is carried out on them: with the old basis
// (t1₀, t2₀) = (t1' − Δ1, t2' − Δ2), a vector w = a·t1₀ + b·t2₀ has new
// components (w·t1', w·t2') = M·(a, b) and w·n' = g·(a, b), where
// M = I − [[t1'·Δ1, t1'·Δ2], [t2'·Δ1, t2'·Δ2]] and g = −(Δ1·n', Δ2·n'),
// then the CPU's length factor from ε = (w·n')²/|w|². Everything small
// (Δ1, Δ2, the normal's change δn) is computed as a difference in closed
// form, never as the difference of two rounded vectors, so at f32 geometry
// a contact that does not turn is carried by exactly the identity and one
// that turns follows the CPU to rounding of the turn.
struct Carry {
    m11: acc,
    m12: acc,
    m21: acc,
    m22: acc,
    g: vec2<acc>,
}

// The carry from the last step's plane to this one: `d` the separation,
// `dd` = (v_j − v_i)·Δt its change over the last particle update, `b` this
// step's basis.
fn carry_of(n: vec3<real>, d: vec3<real>, dist: real, dist2: real, dd: vec3<real>, axis: u32, b: Basis) -> Carry {
    // δn = n' − n₀ with n₀ = (d − Δd)/L₀: n'(L₀ − L)/L₀ + Δd/L₀, and
    // L₀ − L = (L₀² − L²)/(L₀ + L).
    let q = dot(dd, dd) - 2.0 * dot(d, dd);
    let inv0 = inverseSqrt(dist2 + q);
    let l0 = (dist2 + q) * inv0;
    let dn = (n * (q / (l0 + dist)) + dd) * inv0;
    // The old basis's factors: e·n₀ = e·n' − e·δn; k = 1/c = (1 − (e·n)²)^−½.
    let de = dn[axis];
    let en0 = b.en - de;
    let c2 = 1.0 - b.en * b.en;
    let c02 = 1.0 - en0 * en0;
    let k0 = inverseSqrt(c02);
    // k' − k₀ = k'k₀(c₀ − c'), c₀ − c' = (e·δn)(e·n' + e·n₀)/(c₀ + c').
    let dk = b.inv_c * k0 * de * (b.en + en0) / (c02 * k0 + c2 * b.inv_c);
    // e·n'k' − e·n₀k₀ = e·n'(k' − k₀) + (e·δn)k₀.
    let dek = b.en * dk + de * k0;
    var e = vec3<real>(0.0);
    e[axis] = 1.0;
    // Δ1 = t1' − t1₀ = e(k' − k₀) − (e·n'k' − e·n₀k₀)n' − e·n₀k₀δn;
    // Δ2 = t2' − t2₀ = n' × Δ1 + δn × (t1' − Δ1).
    let d1 = e * dk - n * dek - (en0 * k0) * dn;
    let d2 = cross(n, d1) + cross(dn, b.t1 - d1);
    return Carry(
        1.0 - acc(dot(b.t1, d1)),
        -acc(dot(b.t1, d2)),
        -acc(dot(b.t2, d1)),
        1.0 - acc(dot(b.t2, d2)),
        -vec2<acc>(vec2<real>(dot(d1, n), dot(d2, n))),
    );
}

// One shear vector carried into this step's plane (CPU:
// law::rotate_into_plane, its series for a tiny turn included).
fn carry(v: vec3<acc>, k: Carry) -> vec3<acc> {
    let l2 = v.x * v.x + v.y * v.y;
    if (l2 == 0.0) {
        return v;
    }
    let vn = k.g.x * v.x + k.g.y * v.y;
    let eps = vn * vn / l2;
    var s: acc;
    if (eps < 1e-6) {
        s = 1.0 + eps * (0.5 + 0.375 * eps);
    } else {
        let p2 = l2 - vn * vn;
        if (p2 <= 0.0) {
            return vec3<acc>(0.0);
        }
        s = sqrt(l2 / p2);
    }
    return vec3<acc>((k.m11 * v.x + k.m12 * v.y) * s, (k.m21 * v.x + k.m22 * v.y) * s, 0.0);
}

fn carry_shear(st: ptr<function, ContactState>, k: Carry) {
    (*st).f_s = carry((*st).f_s, k);
    for (var u = 0u; u < K; u++) {
        (*st).k_s[u] = carry((*st).k_s[u], k);
    }
    (*st).sd = carry((*st).sd, k);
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
    let j = pl.y & PAIR_INDEX_MASK;
    let law = load_law((pl.x >> PAIR_LAW_SHIFT) & PAIR_LAW_MASK);
    let g = contact_geometry[c];
    let rs = reference_separation[c];
    // Separation from the reference one plus the displacements: no large
    // absolute coordinates in f32.
    let ui = load_displacement(i);
    let uj = load_displacement(j);
    let d = rs.xyz + (uj - ui);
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
        a_i = (dist2 + rs.w) * 0.5 * inv;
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
    let db = c * 2u;
    let w0 = contact_damage[db];
    let broken = w0 < 0.0;
    var max_opening = w0;
    if (broken) {
        max_opening = -w0 - BROKEN_MARK;
    }
    // D = 1 broken, else 0 here: the softening step derives its D from the
    // maxima (it only ever raises D to that), the other laws' is 0.
    var st = unpack_contact_state(
        vec4<acc>(nrm.x, nrm.y, acc(max_opening), select(acc(0.0), acc(1.0), broken)),
        kelvin_n,
    );
    let shear = SHEAR && law.alpha > 0.0;
    var du_s = vec3<real>(0.0);
    var basis: Basis;
    if (SHEAR) {
        let axis = (pl.y >> PAIR_AXIS_SHIFT) & 3u;
        basis = tangent_basis(n, axis);
        let base = c * 2u * (K + 2u);
        st.f_s = load2(base);
        st.sd = load2(base + 2u);
        for (var k = 0u; k < K; k++) {
            st.k_s[k] = load2(base + 4u + 2u * k);
        }
        st.max_shear = acc(contact_damage[db + 1u]);
        if (shear) {
            let du = (vrel - vn * n) * dt;
            du_s = vec3<real>(dot(du, basis.t1), dot(du, basis.t2), 0.0);
            carry_shear(&st, carry_of(n, d, dist, dist2, (vj.xyz - vi.xyz) * dt, axis, basis));
        }
    }
    step_contact(law, &st, g.x, g.y, 1.0 / g.x, vn * dt, du_s);
    // Store the state.
    contact_normal[c] = vec2<acc>(st.f_n, st.opening);
    var w0_new = real(st.max_opening);
    if (st.broken) {
        w0_new = -w0_new - BROKEN_MARK;
    }
    contact_damage[db] = w0_new;
    contact_damage[db + 1u] = real(st.max_shear);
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
        let base = c * 2u * (K + 2u);
        store2(base, st.f_s);
        store2(base + 2u, st.sd);
        for (var k = 0u; k < K; k++) {
            store2(base + 4u + 2u * k, st.k_s[k]);
        }
        f += basis.t1 * real(st.f_s.x) + basis.t2 * real(st.f_s.y);
    }
    let fb = c * force_words();
    contact_force[fb] = f.x;
    contact_force[fb + 1u] = f.y;
    contact_force[fb + 2u] = f.z;
    if (ROTATION) {
        var a_base = a_i;
        var a_other = a_j;
        if ((pl.x & PAIR_BASE_J) != 0u) {
            a_base = a_j;
            a_other = a_i;
        }
        let m = cross(n, f);
        contact_force[fb + 3u] = a_base * m.x;
        contact_force[fb + 4u] = a_base * m.y;
        contact_force[fb + 5u] = a_base * m.z;
        contact_arm_ratio[c] = a_other / a_base;
    }
}
