// The measures' total: one invocation adds the chunk records of
// measures.wgsl in chunk order into record 0 (the largest ratio as a
// maximum), so the result does not depend on scheduling.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> measure_reals: array<acc>;
@group(0) @binding(2) var<storage, read_write> measure_counts: array<u32>;

@compute @workgroup_size(1)
fn main() {
    let chunks = measure_chunks();
    for (var k = 0u; k < MEASURE_REALS; k++) {
        var s: acc = 0.0;
        for (var g = 1u; g <= chunks; g++) {
            let x = measure_reals[g * MEASURE_REALS + k];
            if (k == M_RATIO) {
                s = max(s, x);
            } else {
                s += x;
            }
        }
        measure_reals[k] = s;
    }
    for (var k = 0u; k < MEASURE_COUNTS; k++) {
        var n = 0u;
        for (var g = 1u; g <= chunks; g++) {
            n += measure_counts[g * MEASURE_COUNTS + k];
        }
        measure_counts[k] = n;
    }
}
