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
// `contact_pair[c] = (i | law << PAIR_LAW_SHIFT | flags, j)`, particle i in
// the low 26 bits, the law in the next four, the flags above (8 bytes a
// contact where (i, j, law, flags) took 16).
const PAIR_LAW_SHIFT: u32 = 26u;
const PAIR_LAW_MASK: u32 = 15u;
const PAIR_INDEX_MASK: u32 = 67108863u;
// The flag of a contact in the notch zone.
const PAIR_NOTCH_ZONE: u32 = 1073741824u;
