// The wall forces of a step (the load cell): the wall particles' spring
// forces that the particle pass left in `wall_part` (top .x, bottom .y),
// summed by one workgroup of WG invocations in a fixed order (strided
// partial sums, then a tree: deterministic), into the history ring at the
// clock's step. The contact pass's workgroup 0 sums the previous step's and
// advances the clock (so a step needs no wall or clock dispatch of its
// own); the wall pass sums a submit's last step once per submit. The
// including shader declares `params`, `clock`, `top`, `bottom`,
// `wall_part` and `wall_force_ring`. CPU mirror: dem::state::wall_forces.

const WALL_LANES: u32 = 256u;
var<workgroup> part_top: array<real, WALL_LANES>;
var<workgroup> part_bottom: array<real, WALL_LANES>;

// Called by every invocation of one workgroup (uniform control flow).
fn wall_sum(l: u32, advance_clock: bool) {
    var ft: real = 0.0;
    for (var k = l; k < params.n_top; k += WG) {
        ft += wall_part[top[k]].x;
    }
    var fb: real = 0.0;
    for (var k = l; k < params.n_bottom; k += WG) {
        fb += wall_part[bottom[k]].y;
    }
    part_top[l] = ft;
    part_bottom[l] = fb;
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s >>= 1u) {
        if (l < s) {
            part_top[l] += part_top[l + s];
            part_bottom[l] += part_bottom[l + s];
        }
        workgroupBarrier();
    }
    // One invocation reads and writes the clock: no other touches it in
    // this dispatch.
    if (l == 0u) {
        let step = clock[0];
        wall_force_ring[step % params.hist_len] = vec2<real>(part_top[0], part_bottom[0]);
        if (advance_clock) {
            clock[0] = step + 1u;
        }
    }
}
