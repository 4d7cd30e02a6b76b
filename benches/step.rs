//! `cargo bench --bench step`: the CPU stepper on the reduced mastic
//! GK-Bilinear scene (shear and rotation on), the throughput target.
//! Steps: `GKDEM_BENCH_STEPS` (default 1000); another scene:
//! `GKDEM_BENCH_SCENE=path.toml`; timed rounds of that many steps:
//! `GKDEM_BENCH_ROUNDS` (default 1). The last line is
//! `contact_updates_per_s: X`, the median of the rounds.

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scene = std::env::var_os("GKDEM_BENCH_SCENE")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("scenarios/paper/mastic/reduced_gk_bilinear.toml"));
    let steps: u64 = env_count("GKDEM_BENCH_STEPS", 1000);
    let sc = match gkdem::scene::load(&scene, &[]) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let rounds = env_count("GKDEM_BENCH_ROUNDS", 1) as u32;
    match gkdem::run::bench::run(
        &sc,
        steps,
        rounds,
        gkdem::run::Backend::Cpu,
        gkdem::gpu::Precision::F32,
    ) {
        Ok(b) => {
            println!(
                "scene: {} ({} particles, {} contacts)",
                b.scene, b.particles, b.contacts
            );
            println!("adapter: {}", b.adapter);
            println!("shear: {}, rotation: {}", b.shear, b.rotation);
            println!("steps: {} in {:.3} s", b.steps, b.wall_s);
            if let Some(rounds) = b.rounds_text() {
                println!("rounds: {rounds}");
            }
            println!("contact_updates_per_s: {:.4e}", b.contact_updates_per_s);
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}

/// A positive integer from the environment variable `name`, `default` when
/// it is unset; anything else exits 2 with the variable and its value.
fn env_count(name: &str, default: u64) -> u64 {
    match std::env::var(name) {
        Err(_) => default,
        Ok(v) => match v.trim().parse::<u64>() {
            Ok(n) if (1..=u64::from(u32::MAX)).contains(&n) => n,
            _ => {
                eprintln!("error: {name} = {v:?}: expected a whole number ≥ 1");
                std::process::exit(2);
            }
        },
    }
}
