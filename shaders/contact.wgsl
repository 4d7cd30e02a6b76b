// The contact pass: one invocation per contact. Geometry from the reference
// separation plus the displacements, increments from the relative velocity
// at the contact point (SPEC §2), the shear history rotated into the new
// plane, the contact law, and the force on i (and its moment arms) stored
// for the gather. CPU mirror: dem::cpu::contact_kernel.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> laws: array<LawRow>;
@group(0) @binding(2) var<storage, read> pair: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read> geom: array<vec4<real>>;
@group(0) @binding(4) var<storage, read> d0: array<vec4<real>>;
@group(0) @binding(5) var<storage, read> x0r: array<vec4<real>>;
@group(0) @binding(6) var<storage, read> disp: array<vec4<real>>;
@group(0) @binding(7) var<storage, read> vel: array<vec4<real>>;
@group(0) @binding(8) var<storage, read> omega: array<vec4<real>>;
@group(0) @binding(9) var<storage, read_write> hist_n: array<vec4<real>>;
@group(0) @binding(10) var<storage, read_write> hist_s: array<vec4<real>>;
@group(0) @binding(11) var<storage, read_write> aux: array<vec4<real>>;
@group(0) @binding(12) var<storage, read_write> sdisp: array<vec4<real>>;
@group(0) @binding(13) var<storage, read_write> fo: array<vec4<real>>;
@group(0) @binding(14) var<storage, read_write> nf: array<vec4<real>>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = gid.x;
    if (c >= params.n_contacts) {
        return;
    }
    let pl = pair[c];
    let i = pl.x;
    let j = pl.y;
    let law = load_law(pl.z);
    let g = geom[c];
    // Separation from the reference one plus the displacements: no large
    // absolute coordinates in f32.
    let d = d0[c].xyz + (disp[j].xyz - disp[i].xyz);
    let dist2 = dot(d, d);
    let dist = sqrt(dist2);
    let inv = 1.0 / dist;
    let n = d * inv;
    var vrel = vel[j].xyz - vel[i].xyz;
    var a_i: real = 0.0;
    var a_j: real = 0.0;
    if (ROTATION) {
        let ri = x0r[i].w;
        let rj = x0r[j].w;
        a_i = (dist2 + ri * ri - rj * rj) * 0.5 * inv;
        a_j = dist - a_i;
        let wi = cross(omega[i].xyz, n);
        let wj = cross(omega[j].xyz, n);
        vrel += -a_j * wj - a_i * wi;
    }
    let vn = dot(vrel, n);
    let dt = params.dt;
    // Load the state (hist_n is a stub without Kelvin units).
    var kelvin_n = vec4<real>(0.0);
    if (K > 0u) {
        kelvin_n = hist_n[c];
    }
    var st = unpack_contact_state(aux[c], kelvin_n);
    let shear = SHEAR && law.alpha > 0.0;
    var du_s = vec3<real>(0.0);
    if (SHEAR) {
        let base = c * (K + 1u);
        st.f_s = hist_s[base].xyz;
        for (var k = 0u; k < K; k++) {
            st.k_s[k] = hist_s[base + 1u + k].xyz;
        }
        let s = sdisp[c];
        st.sd = s.xyz;
        st.max_shear = s.w;
        if (shear) {
            du_s = (vrel - vn * n) * dt;
            rotate_shear(&st, n);
        }
    }
    step_contact(law, &st, g.x, g.y, g.z, vn * dt, du_s);
    // Store the state.
    aux[c] = packed_aux(st);
    if (K > 0u) {
        hist_n[c] = packed_kelvin_n(st);
    }
    var f = n * st.f_n;
    if (SHEAR) {
        let base = c * (K + 1u);
        hist_s[base] = vec4<real>(st.f_s, 0.0);
        for (var k = 0u; k < K; k++) {
            hist_s[base + 1u + k] = vec4<real>(st.k_s[k], 0.0);
        }
        sdisp[c] = vec4<real>(st.sd, st.max_shear);
        f += st.f_s;
    }
    fo[c] = vec4<real>(f, a_i);
    if (ROTATION) {
        nf[c] = vec4<real>(cross(n, f), a_j);
    }
}
