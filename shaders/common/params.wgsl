// Run constants shared by every pass (host mirror: src/gpu/layout.rs). The
// reals are `acc` (f64 at mixed precision): the wall's displacement and the
// displacement updates use Δt as the CPU does.
struct Params {
    dt: acc,
    damping: acc,
    velocity: acc,
    spare: acc,
    n_contacts: u32,
    n_particles: u32,
    n_top: u32,
    n_bottom: u32,
    hist_len: u32,
    spare1: u32,
    spare2: u32,
    spare3: u32,
}

// A contact's pair word (host mirror: src/gpu/layout.rs, `pair_word`):
// `contact_pair[c] = (i | law << PAIR_LAW_SHIFT | flags, j | axis <<
// PAIR_AXIS_SHIFT)`, particles i and j in the low 26 bits of each half, the
// law in the next four, the flags above (8 bytes a contact where (i, j,
// law, flags) took 16).
const PAIR_LAW_SHIFT: u32 = 26u;
const PAIR_LAW_MASK: u32 = 15u;
const PAIR_INDEX_MASK: u32 = 67108863u;
// The flag of a contact in the notch zone.
const PAIR_NOTCH_ZONE: u32 = 1073741824u;
// The flag of a contact whose torque record is j's (the longer arm).
const PAIR_BASE_J: u32 = 2147483648u;
// The tangent axis above j in the second half (tangent_basis in contact.wgsl).
const PAIR_AXIS_SHIFT: u32 = 26u;
// The CSR flag of the entry that scales the torque record by the arm ratio
// (bit 31 is the host's SIDE_J).
const CSR_ARM_RATIO: u32 = 1073741824u;

// Words of a contact's gather record (contact_force): the force, then the
// base side's torque with rotation.
fn force_words() -> u32 {
    return select(3u, 6u, ROTATION);
}

// A broken contact's mark in its damage words (host mirror:
// gpu::layout::BROKEN_MARK): the first word holds −(max u_n) − BROKEN_MARK,
// below zero exactly when broken (max u_n ≥ 0); D is 1 then, and else
// derived from the largest displacements (law/bilinear.wgsl).
const BROKEN_MARK = 1e-30;
