// Kernel test: one law step on given states and increments (no geometry),
// for the GPU-vs-CPU comparison on random contacts (tests/gpu.rs).
// Per case: the state in `cases` as a PackedContact, and the inputs
// (scale, area, inv_scale, law) and increments (du_n, du_s) in `input`
// (`real`; the states are `acc`).

@group(0) @binding(0) var<storage, read> laws: array<LawRow>;
@group(0) @binding(1) var<storage, read> input: array<vec4<real>>;
@group(0) @binding(2) var<storage, read_write> cases: array<PackedContact>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = gid.x;
    if (c >= arrayLength(&input) / 2u) {
        return;
    }
    let geo = input[2u * c];
    let inc = input[2u * c + 1u];
    let law = load_law(u32(geo.w));
    let packed = cases[c];
    var st = unpack_contact_state(packed.normal, packed.kelvin_normal);
    st.sd = packed.shear_displacement.xyz;
    st.max_shear = packed.shear_displacement.w;
    st.f_s = packed.shear[0].xyz;
    for (var k = 0u; k < 4u; k++) {
        st.k_s[k] = packed.shear[1u + k].xyz;
    }
    step_contact(law, &st, geo.x, geo.y, geo.z, inc.x, inc.yzw);
    var out: PackedContact;
    out.normal = packed_aux(st);
    out.kelvin_normal = packed_kelvin_n(st);
    out.shear_displacement = vec4<acc>(st.sd, st.max_shear);
    out.shear[0] = vec4<acc>(st.f_s, 0.0);
    for (var k = 0u; k < 4u; k++) {
        out.shear[1u + k] = vec4<acc>(st.k_s[k], 0.0);
    }
    cases[c] = out;
}
