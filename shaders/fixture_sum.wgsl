// Each fixture's force on the specimen, summed on the device over its
// candidates' last loads (one workgroup; the host reads F vectors back
// where it would read every candidate). CPU mirror: the
// `force_on_specimen` sum in dem::fixture::Fixtures::apply.

@group(0) @binding(0) var<storage, read> fixture_candidate: array<vec2<u32>>;
@group(0) @binding(1) var<storage, read> fixture_load: array<vec4<real>>;
@group(0) @binding(2) var<storage, read_write> fixture_reaction: array<vec4<acc>>;

var<workgroup> part: array<vec4<acc>, 64>;

@compute @workgroup_size(64)
fn main(@builtin(local_invocation_index) l: u32) {
    let nc = arrayLength(&fixture_candidate);
    let nf = arrayLength(&fixture_reaction);
    for (var f = 0u; f < nf; f++) {
        var s = vec4<acc>(0.0);
        for (var c = l; c < nc; c += 64u) {
            if (fixture_candidate[c].y == f) {
                s += vec4<acc>(vec3<acc>(fixture_load[2u * c].xyz), 1.0);
            }
        }
        part[l] = s;
        workgroupBarrier();
        for (var h = 32u; h > 0u; h >>= 1u) {
            if (l < h) {
                part[l] += part[l + h];
            }
            workgroupBarrier();
        }
        if (l == 0u) {
            fixture_reaction[f] = part[0];
        }
        workgroupBarrier();
    }
}
