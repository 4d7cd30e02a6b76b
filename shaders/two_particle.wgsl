// The two-particle test of §4 on the GPU: one invocation steps the single
// kinematic contact CHUNK steps per dispatch (state kept in buffers between
// dispatches), tracking the peak over every step and writing a sample every
// `sample_every` steps. CPU mirror: run::two_particle.

@group(0) @binding(0) var<storage, read> laws: array<LawRow>;
@group(0) @binding(1) var<storage, read> contact_setup: array<vec4<real>>;
@group(0) @binding(2) var<storage, read_write> state: array<vec4<acc>>;
@group(0) @binding(3) var<storage, read_write> control: array<u32>;
@group(0) @binding(4) var<storage, read_write> peak: array<real>;
@group(0) @binding(5) var<storage, read_write> samples: array<vec2<real>>;

override CHUNK: u32 = 65536u;
const NONE: u32 = 0xffffffffu;

@compute @workgroup_size(1)
fn main() {
    // control: total steps, sample interval, steps done, break step, peak step.
    let total = control[0];
    let every = control[1];
    let g = contact_setup[0];
    let du = contact_setup[1].x;
    let law = load_law(0u);
    var st = unpack_contact_state(state[0], state[1]);
    let comp = state[2];
    st.f_n_c = comp.x;
    let kc = state[3];
    st.k_n_c = array<acc, 4>(kc.x, kc.y, kc.z, kc.w);
    var best = peak[0];
    // In f32 the opening (up to 1e-4 m) cannot absorb increments of 1e-11 m
    // one by one (its ulp is ~1e-12 m, so each addition rounds by several
    // per cent, always the same way): the kinematic opening is the
    // prescribed displacement, (step − 1)·Δu before this step's increment.
    for (var i = 0u; i < CHUNK; i++) {
        let step = control[2] + 1u;
        if (step > total || control[3] != NONE) {
            break;
        }
        if (SINGLE && !st.broken) {
            st.opening = acc(step - 1u) * acc(du);
        }
        step_contact(law, &st, g.x, g.y, g.z, du, vec3<real>(0.0));
        control[2] = step;
        let stress = real(st.f_n) / g.y;
        if (stress > best) {
            best = stress;
            control[4] = step;
        }
        if (st.broken) {
            control[3] = step;
        }
        if (step % every == 0u) {
            samples[step / every] = vec2<real>(stress, st.damage);
        }
    }
    peak[0] = best;
    state[0] = packed_aux(st);
    state[1] = packed_kelvin_n(st);
    state[2] = vec4<acc>(st.f_n_c, 0.0, 0.0, 0.0);
    state[3] = vec4<acc>(st.k_n_c[0], st.k_n_c[1], st.k_n_c[2], st.k_n_c[3]);
}
