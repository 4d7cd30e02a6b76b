//! `gkdem sweep` and `gkdem collect` on the local backend (issue 12, item 2,
//! local part): the grid's product, zipped lists and explicit variants, one
//! folder per variant, one column per swept parameter, CSV quoting that
//! survives quotes and commas in labels, and a re-run that skips what is
//! finished.

use std::path::Path;
use std::process::Command;

fn gkdem() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gkdem"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn a_local_sweep_runs_collects_and_skips_what_is_finished() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = root().join("scenarios/paper/two_particle/gk_bilinear.toml");
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            r#"[sweep]
name = "tp_sweep"
title = "velocity × strength"
scene = "{}"
[sweep.grid]
"loading.velocity" = ["2e-5 m/s", "4e-5 m/s"]
"contacts.mastic_mastic.tensile_strength" = ["1.5 MPa", "2.0 MPa"]
[[sweep.variant]]
label = 'a "quoted", comma label'
set = {{ "contacts.mastic_mastic.fracture_energy_mode_i" = "0.1 N/mm" }}
"#,
            scene.display()
        ),
    )
    .expect("write");
    let out = dir.path().join("out");
    let o = gkdem()
        .args(["sweep", "--dry-run", "--out"])
        .arg(&out)
        .arg(&sweep)
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let listing = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(listing.contains("5 variants"), "{listing}");
    assert!(!out.exists(), "a dry run writes nothing");
    let run = || {
        let o = gkdem()
            .args(["sweep", "--backend", "cpu", "--out"])
            .arg(&out)
            .arg(&sweep)
            .output()
            .expect("spawn");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let first = run();
    assert_eq!(first.matches(" ran").count(), 5, "{first}");
    let csv_text = std::fs::read_to_string(out.join("results.csv")).expect("results.csv");
    let mut r = csv::Reader::from_reader(csv_text.as_bytes());
    let headers: Vec<String> = r
        .headers()
        .expect("headers")
        .iter()
        .map(String::from)
        .collect();
    for col in [
        "loading.velocity",
        "contacts.mastic_mastic.tensile_strength",
        "contacts.mastic_mastic.fracture_energy_mode_i",
        "peak_stress_pa",
        "end_reason",
    ] {
        assert!(
            headers.iter().any(|h| h == col),
            "no column {col}: {headers:?}"
        );
    }
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.expect("row")).collect();
    assert_eq!(rows.len(), 5);
    let label = headers.iter().position(|h| h == "label").expect("label");
    assert_eq!(&rows[4][label], "a \"quoted\", comma label");
    // Rows 0–3 are the grid (velocity outer, strength inner): a higher
    // σ_t gives a higher GK-Bilinear peak at the same velocity.
    let peak = headers
        .iter()
        .position(|h| h == "peak_stress_pa")
        .expect("peak");
    let p = |i: usize| rows[i][peak].parse::<f64>().expect("number");
    assert!(
        p(1) > p(0) && p(3) > p(2),
        "peaks {:?}",
        (0..4).map(p).collect::<Vec<_>>()
    );
    assert!(out.join("overlay.png").is_file() && out.join("results.md").is_file());
    let md = std::fs::read_to_string(out.join("results.md")).expect("md");
    assert!(md.contains("a \"quoted\", comma label"));
    // A re-run skips every finished variant and collects the same results.
    let second = run();
    assert_eq!(second.matches("finished: skipped").count(), 5, "{second}");
    let again = std::fs::read_to_string(out.join("results.csv")).expect("results.csv");
    let strip = |t: &str| -> Vec<String> {
        let mut r = csv::Reader::from_reader(t.as_bytes());
        let wall = r
            .headers()
            .expect("h")
            .iter()
            .position(|h| h == "wall_s")
            .expect("wall");
        r.records()
            .map(|x| {
                let x = x.expect("row");
                x.iter()
                    .enumerate()
                    .filter(|(i, _)| *i != wall)
                    .map(|(_, c)| c.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect()
    };
    assert_eq!(strip(&csv_text), strip(&again));
    // collect alone, on the folder.
    let o = gkdem().arg("collect").arg(&out).output().expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("5 finished variants"));
}

#[test]
fn bad_sweeps_are_refused_with_the_key() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = root().join("scenarios/paper/two_particle/gk_bilinear.toml");
    for (body, key) in [
        ("[sweep.grid]\n\"loading.velocity\" = []\n", "sweep.grid.loading.velocity"),
        (
            "[sweep.zip]\n\"loading.velocity\" = [\"2e-5 m/s\"]\n\"time.dt\" = [\"1e-7 s\", \"2e-7 s\"]\n",
            "sweep.zip",
        ),
        ("", "sweep"),
    ] {
        let p = dir.path().join("bad.toml");
        std::fs::write(
            &p,
            format!("[sweep]\nname = \"bad\"\nscene = \"{}\"\n{body}", scene.display()),
        )
        .expect("write");
        let o = gkdem().args(["sweep", "--dry-run"]).arg(&p).output().expect("spawn");
        assert_eq!(o.status.code(), Some(2), "{body}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains(key), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

/// A study file in the format before sweeps (`[study]`, `[[variant]]`) is
/// still read, as the sweep it is: each variant with its scene and panel.
#[test]
fn an_old_style_study_file_runs_as_a_sweep_with_panels() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenes = root().join("scenarios/paper/two_particle");
    let study = dir.path().join("study.toml");
    std::fs::write(
        &study,
        format!(
            r#"[study]
name = "old_style"
title = "two laws"
[[variant]]
label = "brittle"
scene = "{0}/gk_brittle.toml"
panel = "(a) brittle"
set = {{ "loading.velocity" = "8e-5 m/s" }}
[[variant]]
label = "bilinear"
scene = "{0}/gk_bilinear.toml"
panel = "(b) bilinear"
set = {{ "loading.velocity" = "8e-5 m/s" }}
"#,
            scenes.display()
        ),
    )
    .expect("write");
    let sw = gkdem::study::sweep::load(&study, &[]).expect("loads as a sweep");
    assert_eq!(sw.name, "old_style");
    let panels: Vec<&str> = sw.variants.iter().map(|(v, _)| v.panel.as_str()).collect();
    assert_eq!(panels, ["(a) brittle", "(b) bilinear"]);
    assert!(sw.variants[0].0.scene_file.ends_with("gk_brittle.toml"));
    assert!(sw.variants[1].0.scene_file.ends_with("gk_bilinear.toml"));
    let out = dir.path().join("out");
    let o = gkdem()
        .args(["study", "--quiet", "--backend", "cpu", "--out"])
        .arg(&out)
        .arg(&study)
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut r = csv::Reader::from_path(out.join("results.csv")).expect("csv");
    let h = r.headers().expect("header").clone();
    assert_eq!(&h[2], "panel", "{h:?}");
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.expect("row")).collect();
    assert_eq!(rows.len(), 2);
    let col = |name: &str| h.iter().position(|x| x == name).expect(name);
    // The brittle contact breaks at its strength; the bilinear one softens
    // and peaks lower at the same rate (paper Fig. 6).
    let peak = |i: usize| rows[i][col("peak_stress_pa")].parse::<f64>().expect("peak");
    assert!(
        peak(0) > peak(1),
        "brittle {} vs bilinear {}",
        peak(0),
        peak(1)
    );
    assert!(out.join("overlay.png").is_file());
}
