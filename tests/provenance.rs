//! Self-describing run folders (issue 12, item 1): `scene.resolved.toml`
//! (every default written out, every override applied) reproduces the run
//! bit for bit, and summary.json says who ran what, where and when.

use std::path::Path;
use std::process::Command;

#[path = "common/cli.rs"]
mod common;

fn gkdem() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gkdem"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn run(out: &Path, scene: &Path, set: &[&str]) {
    let mut c = gkdem();
    c.args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(out)
        .arg(scene);
    for s in set {
        c.args(["--set", s]);
    }
    let o = c.output().expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn is_rfc3339(s: &str) -> bool {
    let b = s.as_bytes();
    s.len() == 20 && b[4] == b'-' && b[7] == b'-' && b[10] == b'T' && b[13] == b':' && b[19] == b'Z'
}

#[test]
fn the_resolved_scene_reproduces_the_run_and_the_summary_says_how_it_ran() {
    let dir = tempfile::tempdir().expect("tempdir");
    let override_ = "contacts.mastic_mastic.tensile_strength=\"3.0 MPa\"";
    let cases = [
        (
            "specimen",
            root().join("scenarios/paper/mastic/reduced_gk_bilinear.toml"),
            [
                &common::SMALL_SPECIMEN[..],
                &["time.end_strain=0.004", override_],
            ]
            .concat(),
        ),
        (
            "two_particle",
            root().join("scenarios/paper/two_particle/gk_bilinear.toml"),
            vec![override_],
        ),
    ];
    for (name, scene, set) in cases {
        let first = dir.path().join(format!("{name}_first"));
        run(&first, &scene, &set);
        let resolved =
            std::fs::read_to_string(first.join("scene.resolved.toml")).expect("resolved");
        assert!(
            resolved.contains("tensile_strength = \"3.0 MPa\""),
            "{name}: the override is in it"
        );
        assert!(
            resolved.contains("stop_below_peak_fraction") && resolved.contains("sample_every"),
            "{name}: defaults written out"
        );
        if name == "specimen" {
            assert!(resolved.contains("damping = 0.7") && resolved.contains("relax_sweeps = 120"));
        }
        let again = dir.path().join(format!("{name}_again"));
        run(&again, &first.join("scene.resolved.toml"), &[]);
        for f in ["stress_strain.csv", "stress_strain.png"] {
            assert_eq!(
                std::fs::read(first.join(f)).expect("first"),
                std::fs::read(again.join(f)).expect("again"),
                "{name}: {f} differs when rerun from scene.resolved.toml"
            );
        }
        let body = |p: &Path| -> String {
            std::fs::read_to_string(p.join("scene.resolved.toml"))
                .expect("resolved")
                .lines()
                .skip(2)
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(
            body(&first),
            body(&again),
            "{name}: resolving a resolved scene changes it"
        );
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(first.join("summary.json")).expect("summary"),
        )
        .expect("json");
        assert_eq!(s["gkdem_version"], env!("CARGO_PKG_VERSION"));
        assert!(!s["source_commit"].as_str().unwrap_or("").is_empty());
        let overrides: Vec<String> =
            serde_json::from_value(s["overrides"].clone()).expect("overrides");
        assert_eq!(
            overrides,
            set.iter().map(|x| x.to_string()).collect::<Vec<_>>(),
            "{name}"
        );
        assert!(s["command_line"].to_string().contains("--set"));
        assert!(!s["host"].as_str().unwrap_or("").is_empty());
        assert!(s["threads"].as_u64().unwrap_or(0) >= 1);
        for t in ["started_utc", "finished_utc"] {
            assert!(
                is_rfc3339(s[t].as_str().unwrap_or("")),
                "{name}: {t} = {}",
                s[t]
            );
        }
        assert!(s["started_utc"].as_str() <= s["finished_utc"].as_str());
    }
}
