//! `cargo bench --bench step`: the CPU stepper on the reduced mastic
//! GK-Bilinear scene (shear and rotation on), the throughput target.
//! Steps: `GKDEM_BENCH_STEPS` (default 1000); another scene:
//! `GKDEM_BENCH_SCENE=path.toml`. The last line is `contact_updates_per_s: X`.

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scene = std::env::var_os("GKDEM_BENCH_SCENE")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("scenarios/paper/mastic/reduced_gk_bilinear.toml"));
    let steps: u64 = std::env::var("GKDEM_BENCH_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let sc = match gkdem::scene::load(&scene, &[]) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    match gkdem::run::bench::run(
        &sc,
        steps,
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
            println!("contact_updates_per_s: {:.4e}", b.contact_updates_per_s);
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
