// Run constants shared by every pass (host mirror: src/gpu/layout.rs).
struct Params {
    dt: real,
    damping: real,
    velocity: real,
    spare: real,
    n_contacts: u32,
    n_particles: u32,
    n_top: u32,
    n_bottom: u32,
    hist_len: u32,
    spare1: u32,
    spare2: u32,
    spare3: u32,
}
