// The clock: one invocation, after every step's passes.

@group(0) @binding(0) var<storage, read_write> clock: array<u32>;

@compute @workgroup_size(1)
fn main() {
    clock[0] = clock[0] + 1u;
}
