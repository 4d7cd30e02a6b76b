// The run's measures of the current state, reduced on the device (issue
// 11, item 2): invocation g sums chunk g of the contacts and of the
// particles, in index order, into record g + 1 (common/measures.wgsl);
// measures_sum.wgsl adds the records in order into record 0. Deterministic,
// no atomics. CPU mirror: dem::measures::Measures::of. The sums are `acc`
// (f64 at mixed precision, where the state they read is f64).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> laws: array<LawRow>;
@group(0) @binding(2) var<storage, read> contact_pair: array<vec2<u32>>;
@group(0) @binding(3) var<storage, read> contact_geometry: array<vec2<real>>;
@group(0) @binding(4) var<storage, read> contact_normal: array<vec2<acc>>;
@group(0) @binding(5) var<storage, read> shear_history: array<acc>;
// 3 words a particle.
@group(0) @binding(6) var<storage, read> displacement: array<acc>;
@group(0) @binding(7) var<storage, read> displacement_c: array<vec4<real>>;
// (v, ω_x) and (ω_y, ω_z): see particle.wgsl.
@group(0) @binding(8) var<storage, read> velocity: array<vec4<real>>;
@group(0) @binding(9) var<storage, read> angular_velocity: array<vec2<real>>;
@group(0) @binding(10) var<storage, read> particle_springs: array<vec4<real>>;
@group(0) @binding(11) var<storage, read> clock: array<u32>;
// Per contact (max u_n with the broken mark, max |u_s|): contact.wgsl.
@group(0) @binding(12) var<storage, read> contact_damage: array<real>;
@group(0) @binding(13) var<storage, read_write> measure_reals: array<acc>;
@group(0) @binding(14) var<storage, read_write> measure_counts: array<u32>;

var<private> sums: array<acc, MEASURE_REALS>;
var<private> counts: array<u32, MEASURE_COUNTS>;

fn tally(k: u32, d: real) {
    sums[k] += acc(d);
    counts[3u * k] += 1u;
    if (d > 0.75) {
        counts[3u * k + 1u] += 1u;
    }
    if (d >= 1.0) {
        counts[3u * k + 2u] += 1u;
    }
}

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let g = gid.x;
    if (g >= measure_chunks()) {
        return;
    }
    for (var k = 0u; k < MEASURE_REALS; k++) {
        sums[k] = 0.0;
    }
    for (var k = 0u; k < MEASURE_COUNTS; k++) {
        counts[k] = 0u;
    }
    var magnitude: acc = 0.0;
    var ratio: real = 0.0;
    let c_end = min((g + 1u) * MEASURE_CHUNK, params.n_contacts);
    for (var c = g * MEASURE_CHUNK; c < c_end; c++) {
        let pl = contact_pair[c];
        let law_index = (pl.x >> PAIR_LAW_SHIFT) & PAIR_LAW_MASK;
        let law = load_law(law_index);
        let a = contact_normal[c];
        let f_n_acc = a.x;
        // F_s's two components in the contact's tangent basis (contact.wgsl):
        // every measure reads only its length.
        var f_s_acc = vec2<acc>(0.0);
        if (SHEAR) {
            let b = c * 2u * (K + 2u);
            f_s_acc = vec2<acc>(shear_history[b], shear_history[b + 1u]);
        }
        magnitude += abs(f_n_acc) + sqrt(dot(f_s_acc, f_s_acc));
        let f_n = real(f_n_acc);
        let f_s = vec2<real>(f_s_acc);
        let geo = contact_geometry[c];
        let inv_scale = 1.0 / geo.x;
        // ½F²/κ with κ = s/(1/E_m) (and α·κ in shear): a lower bound.
        sums[M_STORED] += acc(0.5 * f_n * f_n * law.inv_em * inv_scale);
        if (law.alpha > 0.0) {
            sums[M_STORED] += acc(0.5 * dot(f_s, f_s) * law.inv_em * inv_scale * law.inv_alpha);
        }
        if (law.damage == DAMAGE_BRITTLE || law.damage == DAMAGE_BILINEAR) {
            let f = sqrt(f_n * f_n + dot(f_s, f_s));
            ratio = max(ratio, f / (max(law.tensile, law.cohesion) * geo.y));
            let w0 = contact_damage[c * 2u];
            var d: real = 1.0;
            if (w0 >= 0.0) {
                d = 0.0;
                if (law.damage == DAMAGE_BILINEAR) {
                    let shear = SHEAR && law.alpha > 0.0;
                    d = min(softening_damage(law, geo.x, geo.y, w0, contact_damage[c * 2u + 1u], shear), 1.0);
                }
            }
            tally(law_index, d);
            tally(3u, d);
            if ((pl.x & PAIR_NOTCH_ZONE) != 0u) {
                tally(4u + law_index, d);
                tally(7u, d);
            }
        }
    }
    // The top wall's displacement at the state's step (the clock is one
    // behind it).
    let wall = params.velocity * acc(clock[0] + 1u) * params.dt;
    let p_end = min((g + 1u) * MEASURE_CHUNK, params.n_particles);
    for (var p = g * MEASURE_CHUNK; p < p_end; p++) {
        var u = vec3<acc>(displacement[3u * p], displacement[3u * p + 1u], displacement[3u * p + 2u]);
        if (SINGLE) {
            u -= vec3<acc>(displacement_c[p].xyz);
        }
        let v = velocity[p].xyz;
        var w = vec3<real>(0.0);
        if (ROTATION) {
            w = vec3<real>(velocity[p].w, angular_velocity[p]);
        }
        let b = vec4<acc>(particle_springs[p]);
        sums[M_KINETIC] += acc(0.5 * dot(v, v)) / b.x;
        if (ROTATION) {
            sums[M_KINETIC] += acc(0.5 * dot(w, w)) / b.y;
        }
        let pull = wall - u.z;
        sums[M_STORED] += 0.5 * b.z * u.z * u.z + 0.5 * b.w * pull * pull;
        sums[M_TOP] += b.w * pull;
        let s = abs(u) + vec3<acc>(abs(v)) + vec3<acc>(abs(w));
        magnitude += s.x + s.y + s.z;
    }
    sums[M_RATIO] = acc(ratio);
    sums[M_MAGNITUDE] = magnitude;
    let r = (g + 1u) * MEASURE_REALS;
    for (var k = 0u; k < MEASURE_REALS; k++) {
        measure_reals[r + k] = sums[k];
    }
    let n = (g + 1u) * MEASURE_COUNTS;
    for (var k = 0u; k < MEASURE_COUNTS; k++) {
        measure_counts[n + k] = counts[k];
    }
}
