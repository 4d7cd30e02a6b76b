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
