// Kernel test: one law step on given states and increments (no geometry),
// for the GPU-vs-CPU comparison on random contacts (tests/gpu.rs).
// Layout per case: state in `cases` (see src/gpu/kernel.rs), and
// per-case inputs (scale, area, inv_scale, law) and increments (du_n, du_s).

@group(0) @binding(0) var<storage, read> laws: array<LawRow>;
@group(0) @binding(1) var<storage, read> input: array<vec4<real>>;
@group(0) @binding(2) var<storage, read_write> cases: array<vec4<real>>;

// Per case: 2 input vec4s, CASE_WORDS state vec4s.
const CASE_WORDS: u32 = 8u;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = gid.x;
    if (c >= arrayLength(&input) / 2u) {
        return;
    }
    let geo = input[2u * c];
    let inc = input[2u * c + 1u];
    let law = load_law(u32(geo.w));
    let b = c * CASE_WORDS;
    var st = unpack_contact_state(cases[b], cases[b + 1u]);
    let s = cases[b + 2u];
    st.sd = s.xyz;
    st.max_shear = s.w;
    st.f_s = cases[b + 3u].xyz;
    for (var k = 0u; k < 4u; k++) {
        st.k_s[k] = cases[b + 4u + k].xyz;
    }
    step_contact(law, &st, geo.x, geo.y, geo.z, inc.x, inc.yzw);
    cases[b] = packed_aux(st);
    cases[b + 1u] = packed_kelvin_n(st);
    cases[b + 2u] = vec4<real>(st.sd, st.max_shear);
    cases[b + 3u] = vec4<real>(st.f_s, 0.0);
    for (var k = 0u; k < 4u; k++) {
        cases[b + 4u + k] = vec4<real>(st.k_s[k], 0.0);
    }
}
