// The layout of the run's measures (host mirror: src/gpu/measures.rs). One
// record per chunk of MEASURE_CHUNK contacts and particles, after record 0,
// which measures_sum.wgsl fills with the total (the only part read back).
// Reals: the damage sums of the 8 tallies (whole: aggregate–aggregate,
// aggregate–mastic, mastic–mastic, all; then the same in the notch zone),
// kinetic energy, stored energy, top plate's pull, the largest
// force-to-strength ratio and the magnitude sum. Counts: per tally the
// damage-capable contacts, those with D > 0.75 and the broken ones.

const MEASURE_CHUNK: u32 = 256u;
const MEASURE_REALS: u32 = 13u;
const MEASURE_COUNTS: u32 = 24u;
const M_KINETIC: u32 = 8u;
const M_STORED: u32 = 9u;
const M_TOP: u32 = 10u;
const M_RATIO: u32 = 11u;
const M_MAGNITUDE: u32 = 12u;

// Chunks (records after record 0) of a specimen.
fn measure_chunks() -> u32 {
    return (max(params.n_contacts, params.n_particles) + MEASURE_CHUNK - 1u) / MEASURE_CHUNK;
}
