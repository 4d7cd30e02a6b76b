//! `gkdem reproduce` end to end: the two-particle cases run through it and
//! the paper's §4 trends read back from what it wrote (not from its own
//! verdicts), a specimen case on a shrunken scene, a stale case, bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[path = "common/cli.rs"]
mod common;

fn gkdem() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gkdem"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn reproduce(scenarios: &Path, out: &Path, publish: Option<&Path>, args: &[&str]) -> Output {
    let mut c = gkdem();
    c.args(["reproduce", "--backend", "cpu", "--quiet", "--scenarios"])
        .arg(scenarios)
        .arg("--out")
        .arg(out)
        .args(args);
    if let Some(p) = publish {
        // A scratch publication: this test binary may be built from a
        // work tree being edited (the guard has its own test below).
        c.arg("--publish").arg(p).arg("--allow-dirty");
    }
    c.output().expect("spawn gkdem")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// One variant row of a study's results.csv.
#[derive(Debug)]
struct Variant {
    label: String,
    panel: String,
    folder: String,
    peak: f64,
    final_strain: f64,
}

fn variants(dir: &Path) -> Vec<Variant> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).expect("results.csv");
    let h = r.headers().expect("headers").clone();
    let col = |n: &str| h.iter().position(|x| x == n).expect(n);
    let (l, p, s, pk, fs) = (
        col("label"),
        col("panel"),
        col("scene"),
        col("peak_stress_pa"),
        col("final_strain"),
    );
    r.records()
        .map(|rec| {
            let rec = rec.expect("row");
            Variant {
                label: rec[l].to_string(),
                panel: rec[p].to_string(),
                folder: rec[s].to_string(),
                peak: rec[pk].parse().expect("peak"),
                final_strain: rec[fs].parse().expect("final strain"),
            }
        })
        .collect()
}

fn panel<'a>(v: &'a [Variant], name: &str) -> Vec<&'a Variant> {
    let p: Vec<_> = v.iter().filter(|x| x.panel == name).collect();
    assert!(!p.is_empty(), "no panel {name}");
    p
}

/// Strain from the peak of a variant's curve until the stress is below
/// half the peak (to the end if it never is), read from its CSV here.
fn softening(dir: &Path) -> f64 {
    let mut r = csv::Reader::from_path(dir.join("stress_strain.csv")).expect("curve");
    let rows: Vec<(f64, f64)> = r
        .records()
        .map(|x| {
            let x = x.expect("row");
            (x[1].parse().unwrap(), x[2].parse().unwrap())
        })
        .collect();
    let (ip, &(e_peak, s_peak)) = rows
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .expect("a curve");
    let end = rows[ip..]
        .iter()
        .find(|r| r.1 < 0.5 * s_peak)
        .unwrap_or(rows.last().unwrap());
    end.0 - e_peak
}

fn rising(x: &[f64]) -> bool {
    x.windows(2).all(|w| w[1] > w[0])
}

fn falling(x: &[f64]) -> bool {
    x.windows(2).all(|w| w[1] < w[0])
}

/// The report's "holds" cell of the first trend row of case `id` whose
/// quantity cell starts with `quantity`.
fn report_holds(report: &str, id: &str, quantity: &str) -> String {
    let section = report
        .split("\n## ")
        .find(|s| s.starts_with(&format!("{id}\n")))
        .unwrap_or_else(|| panic!("no section {id}"));
    let row = section
        .lines()
        .find(|l| {
            l.split('|')
                .nth(2)
                .is_some_and(|q| q.trim().starts_with(quantity))
        })
        .unwrap_or_else(|| panic!("no {quantity} row in {id}"));
    row.split('|').nth(5).unwrap().trim().to_string()
}

#[test]
fn the_two_particle_cases_run_through_reproduce_and_show_the_papers_section_4_trends() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, publish) = (tmp.path().join("runs"), tmp.path().join("pub"));
    let scenarios = root().join("scenarios");
    let o = reproduce(&scenarios, &out, Some(&publish), &["two_particle"]);
    assert!(o.status.success(), "{}", text(&o));
    let results = publish.join("results");
    let report = std::fs::read_to_string(publish.join("RESULTS.md")).expect("RESULTS.md");

    // §4.1 (Fig. 6): the brittle peak is the strength at every velocity and
    // the contact breaks sooner when pulled faster; the bilinear peak rises
    // with the velocity and never reaches the 2.0 MPa input.
    let v = variants(&results.join("fig06"));
    let brittle = panel(&v, "(a) GK-Brittle");
    for b in &brittle {
        assert!((b.peak - 2.0e6).abs() < 2.0e6 * 1e-4, "{b:?}");
    }
    assert!(falling(
        &brittle.iter().map(|b| b.final_strain).collect::<Vec<_>>()
    ));
    let bilinear: Vec<f64> = panel(&v, "(b) GK-Bilinear")
        .iter()
        .map(|b| b.peak)
        .collect();
    assert!(
        rising(&bilinear) && bilinear.iter().all(|p| *p < 2.0e6),
        "{bilinear:?}"
    );

    // §4.2 (Fig. 7): the brittle peak is the input strength and the strain
    // at failure grows with it; a stronger bilinear contact softens sooner.
    let v = variants(&results.join("fig07"));
    let brittle = panel(&v, "(a) GK-Brittle");
    for (b, s) in brittle.iter().zip([1.0e6, 1.5e6, 2.0e6]) {
        assert!((b.peak - s).abs() < s * 1e-3, "{b:?}");
    }
    assert!(rising(
        &brittle.iter().map(|b| b.final_strain).collect::<Vec<_>>()
    ));
    let soft: Vec<f64> = panel(&v, "(b) GK-Bilinear")
        .iter()
        .map(|b| softening(&out.join("fig07").join(&b.folder)))
        .collect();
    assert!(falling(&soft), "{soft:?}");

    // §4.4 (Fig. 9): a higher G_I raises the peak and the post-peak ductility.
    let v = variants(&results.join("fig09"));
    let peaks: Vec<f64> = v.iter().map(|b| b.peak).collect();
    let soft: Vec<f64> = v
        .iter()
        .map(|b| softening(&out.join("fig09").join(&b.folder)))
        .collect();
    assert!(rising(&peaks) && rising(&soft), "{peaks:?} {soft:?}");

    // §4.6 (Fig. 11): the brittle peak does not depend on the GK
    // parameters; a stiffer κ_m or κ_i, and a larger η_m, make it more brittle.
    let v = variants(&results.join("fig11"));
    for b in &v {
        assert!((b.peak - 2.0e6).abs() < 2.0e6 * 1e-3, "{b:?}");
    }
    let stiff = panel(&v, "(a) stiffnesses");
    assert!(stiff[1..]
        .iter()
        .all(|b| b.final_strain <= stiff[0].final_strain));
    let visc = panel(&v, "(b) viscosities");
    let eta_m = visc
        .iter()
        .find(|b| b.label == "ηm +25 %")
        .expect("ηm variant");
    assert!(eta_m.final_strain < visc[0].final_strain);

    // §4.6 (Fig. 12): the bilinear peak is only slightly influenced.
    let v = variants(&results.join("fig12"));
    for b in &v {
        assert!((b.peak - v[0].peak).abs() < 0.1 * v[0].peak, "{b:?}");
    }

    // The report's verdicts agree with the data read here, the one that
    // does not hold (Fig. 10's softening) included.
    assert_eq!(
        report_holds(&report, "fig06", "peak stress (MPa) rises"),
        "yes"
    );
    assert_eq!(report_holds(&report, "fig09", "post-peak strain"), "yes");
    let v = variants(&results.join("fig10"));
    let soft10: Vec<f64> = v
        .iter()
        .map(|b| softening(&out.join("fig10").join(&b.folder)))
        .collect();
    let want = if rising(&soft10) { "yes" } else { "**no**" };
    assert_eq!(report_holds(&report, "fig10", "post-peak strain"), want);
    // The published table's softening column is the curves' (read here).
    let mut r = csv::Reader::from_path(results.join("fig10/results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let so = h
        .iter()
        .position(|x| x == "softening_strain")
        .expect("softening column");
    for (rec, mine) in r.records().zip(&soft10) {
        let theirs: f64 = rec.unwrap()[so].parse().unwrap();
        assert!((theirs - mine).abs() <= 1e-12, "{theirs} vs {mine}");
    }
    // Studies publish their table and overlay, not every variant's folder.
    assert!(!results.join("fig10").join(&v[0].folder).exists());
    for id in [
        "fig06", "fig07", "fig08", "fig09", "fig10", "fig11", "fig12",
    ] {
        assert!(
            results.join(id).join("overlay.png").is_file(),
            "{id} overlay"
        );
        assert!(
            report.contains(&format!("](results/{id}/overlay.png)")),
            "{id} image link"
        );
    }

    // Finished cases are listed so and skipped when asked again.
    let o = reproduce(&scenarios, &out, None, &["--list", "two_particle"]);
    assert!(o.status.success());
    let listing = text(&o);
    // The run folders' own states (the checkout's published ones follow
    // "; published:" on each line).
    let own: String = listing
        .lines()
        .map(|l| l.split("; published:").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    assert_eq!(own.matches("finished").count(), 7, "{listing}");
    let mut again = gkdem();
    again
        .args(["reproduce", "fig09", "--backend", "cpu", "--scenarios"])
        .arg(&scenarios)
        .arg("--out")
        .arg(&out);
    let o = again.output().unwrap();
    assert!(
        o.status.success() && text(&o).contains("finished before: skipped"),
        "{}",
        text(&o)
    );
}

/// A copy of the scenarios folder to edit.
fn scenarios_copy(to: &Path) -> PathBuf {
    fn copy(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let e = e.unwrap();
            let p = e.path();
            if p.is_dir() {
                copy(&p, &to.join(e.file_name()));
            } else {
                std::fs::copy(&p, to.join(e.file_name())).unwrap();
            }
        }
    }
    let dir = to.join("scenarios");
    copy(&root().join("scenarios"), &dir);
    dir
}

#[test]
fn list_shows_the_checkouts_published_cases_without_run_folders() {
    // A fresh checkout: published results in docs/ beside the scenarios,
    // no run folders. The listing says both, without --publish.
    let tmp = tempfile::tempdir().unwrap();
    let scen = scenarios_copy(tmp.path());
    let docs = tmp.path().join("docs");
    let o = reproduce(&scen, &tmp.path().join("first"), Some(&docs), &["fig09"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = reproduce(
        &scen,
        &tmp.path().join("fresh"),
        None,
        &["--list", "fig09", "fig10"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let listing = text(&o);
    let line = |id: &str| {
        listing
            .lines()
            .find(|l| l.starts_with(id))
            .unwrap_or_else(|| panic!("no {id} line in {listing}"))
            .to_string()
    };
    assert!(
        line("fig09").contains("not run; published: finished"),
        "{listing}"
    );
    assert!(line("fig10").contains("published: not run"), "{listing}");
    // Without a docs/results beside the scenarios there is no such column.
    std::fs::remove_dir_all(&docs).unwrap();
    let o = reproduce(&scen, &tmp.path().join("fresh"), None, &["--list", "fig09"]);
    assert!(!text(&o).contains("published"), "{}", text(&o));
}

#[test]
fn a_case_whose_scene_changed_is_stale_until_run_fresh() {
    let tmp = tempfile::tempdir().unwrap();
    let scen = scenarios_copy(tmp.path());
    let out = tmp.path().join("runs");
    let o = reproduce(&scen, &out, None, &["fig09"]);
    assert!(o.status.success(), "{}", text(&o));
    let base = scen.join("paper/two_particle/gk_bilinear.toml");
    let t = std::fs::read_to_string(&base).unwrap();
    assert!(t.contains("tensile_strength = \"2.0 MPa\""));
    std::fs::write(
        &base,
        t.replace(
            "tensile_strength = \"2.0 MPa\"",
            "tensile_strength = \"2.2 MPa\"",
        ),
    )
    .unwrap();

    let o = reproduce(&scen, &out, None, &["--list", "fig09"]);
    assert!(text(&o).contains("stale"), "{}", text(&o));
    let o = reproduce(&scen, &out, None, &["fig09"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--fresh"), "{}", text(&o));
    let o = reproduce(&scen, &out, None, &["fig09", "--fresh"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = reproduce(&scen, &out, None, &["--list", "fig09"]);
    assert!(text(&o).contains("finished"), "{}", text(&o));
    // The rerun is of the edited scene: its reference peak moved.
    let v = variants(&out.join("fig09"));
    let resolved = std::fs::read_to_string(
        out.join("fig09")
            .join(&v[1].folder)
            .join("scene.resolved.toml"),
    )
    .unwrap();
    assert!(resolved.contains("2.2 MPa"), "{resolved}");
}

/// A copy of the scenarios under `to` with the reduced GK-Brittle scene
/// shrunken by the end-to-end tests' overrides (it ends in seconds): the
/// scenarios folder, the scene file and its document (written).
fn small_reduced_brittle(to: &Path) -> (PathBuf, PathBuf, toml::Value) {
    let scen = scenarios_copy(to);
    let scene = scen.join("paper/mastic/reduced_gk_brittle.toml");
    let mut doc: toml::Value = toml::from_str(&std::fs::read_to_string(&scene).unwrap()).unwrap();
    for s in common::SMALL_SPECIMEN {
        gkdem::scene::apply_override("test", &mut doc, s).unwrap();
    }
    std::fs::write(&scene, toml::to_string(&doc).unwrap()).unwrap();
    (scen, scene, doc)
}

#[test]
fn a_specimen_case_runs_publishes_and_reports_its_counts() {
    // The reduced GK-Brittle case on a shrunken copy of its scene (the
    // same overrides the other end-to-end tests use), so it ends in seconds.
    let tmp = tempfile::tempdir().unwrap();
    let (scen, scene, mut doc) = small_reduced_brittle(tmp.path());
    let (out, publish) = (tmp.path().join("runs"), tmp.path().join("pub"));
    let o = reproduce(
        &scen,
        &out,
        Some(&publish),
        &["reduced_gk_brittle", "--checkpoint-every", "200"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let case = publish.join("results/reduced_gk_brittle");
    for f in [
        "summary.json",
        "stress_strain.csv",
        "stress_strain.png",
        "damage_map.png",
        "scene.resolved.toml",
    ] {
        assert!(case.join(f).is_file(), "{f} not published");
    }
    // The checkpoint and the snapshots stay in the run folder.
    assert!(out.join("reduced_gk_brittle/checkpoint.bin").is_file());
    assert!(!case.join("checkpoint.bin").exists() && !case.join("vtk").exists());
    // The report's broken count is the curve's last row, read here.
    let mut r = csv::Reader::from_path(case.join("stress_strain.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let bcol = h.iter().position(|x| x == "broken").unwrap();
    let last = r.records().last().unwrap().unwrap();
    let broken: u64 = last[bcol].parse().unwrap();
    let report = std::fs::read_to_string(publish.join("RESULTS.md")).unwrap();
    let row = report
        .lines()
        .find(|l| l.starts_with("| broken contacts at the end |"))
        .expect("broken row");
    assert_eq!(
        row.split('|').nth(2).unwrap().trim(),
        broken.to_string(),
        "{row}"
    );
    assert!(row.contains("| 704 |"), "{row}");
    assert!(report.contains("](results/reduced_gk_brittle/damage_map.png)"));
    // A hand-written note is kept and put into the report.
    std::fs::write(case.join("notes.md"), "Measured: a note.\n").unwrap();
    let o = reproduce(
        &scen,
        &out,
        Some(&publish),
        &["reduced_gk_brittle", "--report-only"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let report = std::fs::read_to_string(publish.join("RESULTS.md")).unwrap();
    assert!(report.contains("Measured: a note."));
    assert!(case.join("notes.md").is_file());
    // The counts table reads the published summary.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case.join("summary.json")).unwrap()).unwrap();
    let particles = summary["particles"].as_u64().unwrap();
    let counts = format!("(from `reduced_gk_brittle`) | particles | {particles} | 8189 |");
    assert!(
        report.contains(&counts),
        "no `{counts}` in the counts table"
    );
    // The scene changes: the published run is of another scene now. It is
    // kept, marked stale, and the report reads none of its figures.
    doc["specimen"]["seed"] = toml::Value::Integer(2);
    std::fs::write(&scene, toml::to_string(&doc).unwrap()).unwrap();
    let o = reproduce(&scen, &out, Some(&publish), &["--report-only"]);
    assert!(o.status.success(), "{}", text(&o));
    let report = std::fs::read_to_string(publish.join("RESULTS.md")).unwrap();
    let status = report
        .lines()
        .find(|l| l.starts_with("| [reduced_gk_brittle](#reduced_gk_brittle)"))
        .expect("status row");
    assert!(
        status.contains("stale") && status.contains("--fresh"),
        "{status}"
    );
    assert!(
        !report.contains("| broken contacts at the end |"),
        "a stale case is compared"
    );
    assert!(
        !report.contains(&counts),
        "the counts table read a stale run"
    );
    assert!(case.join("summary.json").is_file() && case.join("stale.txt").is_file());
}

#[test]
fn bad_cases_and_folders_are_refused_with_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let o = reproduce(&root().join("scenarios"), tmp.path(), None, &["fig99"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("fig99") && text(&o).contains("reduced_gk_brittle"));
    let o = reproduce(&tmp.path().join("nowhere"), tmp.path(), None, &["--list"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--scenarios"), "{}", text(&o));
}

#[test]
fn a_case_that_ended_by_the_post_peak_drop_stays_at_its_end_when_its_end_strain_moves() {
    // The shrunken reduced GK-Brittle case, stopped by the post-peak drop
    // well before its end strain. Moving the end strain (up, or down but
    // not below where it stopped) changes nothing the run did: it is the
    // case's run, finished, neither stale nor short. An end below where it
    // stopped is another run (the case would have stopped sooner): stale.
    let tmp = tempfile::tempdir().unwrap();
    let (scen, scene, mut doc) = small_reduced_brittle(tmp.path());
    doc["time"]["end_strain"] = toml::Value::Float(0.05);
    doc["time"]
        .as_table_mut()
        .unwrap()
        .insert("stop_below_peak_fraction".into(), toml::Value::Float(0.8));
    std::fs::write(&scene, toml::to_string(&doc).unwrap()).unwrap();
    let (out, publish) = (tmp.path().join("runs"), tmp.path().join("pub"));
    let o = reproduce(&scen, &out, Some(&publish), &["reduced_gk_brittle"]);
    assert!(o.status.success(), "{}", text(&o));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("reduced_gk_brittle/summary.json")).unwrap(),
    )
    .unwrap();
    let reason = summary["end_reason"].as_str().unwrap();
    assert!(reason.starts_with("stress fell below 0.8"), "{reason}");
    let stopped_at = summary["final_strain"].as_f64().unwrap();
    assert!(stopped_at < 0.02, "stopped at {stopped_at}");
    let case = publish.join("results/reduced_gk_brittle");
    for end in [0.08, 0.02, stopped_at * 1.01] {
        doc["time"]["end_strain"] = toml::Value::Float(end);
        std::fs::write(&scene, toml::to_string(&doc).unwrap()).unwrap();
        let o = reproduce(&scen, &out, None, &["--list", "reduced_gk_brittle"]);
        let list = text(&o);
        assert!(
            list.contains("finished") && !list.contains("stale") && !list.contains("in progress"),
            "end {end}: {list}"
        );
        let o = reproduce(&scen, &out, Some(&publish), &["--report-only"]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(
            !case.join("stale.txt").exists() && !case.join("short.txt").exists(),
            "end {end}: the published run was marked"
        );
    }
    doc["time"]["end_strain"] = toml::Value::Float(stopped_at * 0.5);
    std::fs::write(&scene, toml::to_string(&doc).unwrap()).unwrap();
    let o = reproduce(&scen, &out, None, &["--list", "reduced_gk_brittle"]);
    assert!(text(&o).contains("stale"), "{}", text(&o));
}

#[test]
fn a_case_whose_end_strain_was_raised_is_unfinished_and_resumes_to_the_new_end() {
    // The shrunken reduced GK-Brittle case, first to an early end strain
    // (well before its peak), then the case's end raised: the run is the
    // case's (not stale), shown unfinished, and a rerun continues it from
    // its checkpoint to the new end instead of starting over.
    let tmp = tempfile::tempdir().unwrap();
    let (scen, scene, mut doc) = small_reduced_brittle(tmp.path());
    doc["time"]["end_strain"] = toml::Value::Float(0.0004);
    std::fs::write(&scene, toml::to_string(&doc).unwrap()).unwrap();
    let (out, publish) = (tmp.path().join("runs"), tmp.path().join("pub"));
    let args = ["reduced_gk_brittle", "--checkpoint-every", "100"];
    let o = reproduce(&scen, &out, Some(&publish), &args);
    assert!(o.status.success(), "{}", text(&o));
    let summary = |dir: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let run = out.join("reduced_gk_brittle");
    let first = summary(&run);
    assert!(first["end_reason"]
        .as_str()
        .unwrap()
        .starts_with("reached time.end_strain"));
    let first_steps = first["steps"].as_u64().unwrap();

    doc["time"]["end_strain"] = toml::Value::Float(0.0008);
    std::fs::write(&scene, toml::to_string(&doc).unwrap()).unwrap();
    let o = reproduce(&scen, &out, None, &["--list", "reduced_gk_brittle"]);
    let list = text(&o);
    assert!(
        list.contains("in progress") && list.contains("resumable") && !list.contains("stale"),
        "{list}"
    );
    // Published before the raise: marked short, shown unfinished, its
    // end-of-test figures not compared.
    let o = reproduce(&scen, &out, Some(&publish), &["--report-only"]);
    assert!(o.status.success(), "{}", text(&o));
    let case = publish.join("results/reduced_gk_brittle");
    assert!(case.join("short.txt").is_file() && !case.join("stale.txt").exists());
    let report = std::fs::read_to_string(publish.join("RESULTS.md")).unwrap();
    let status = report
        .lines()
        .find(|l| l.starts_with("| [reduced_gk_brittle](#reduced_gk_brittle)"))
        .expect("status row");
    assert!(status.contains("in progress"), "{status}");
    // Stopped before its peak: not even the peak is compared.
    let peak = report
        .lines()
        .find(|l| l.starts_with("| peak stress, gross section (MPa) |"))
        .expect("peak row");
    assert!(peak.contains("run not finished: not compared"), "{peak}");

    // Not quiet: the case's line says what was done.
    let o = gkdem()
        .args(["reproduce", "--backend", "cpu", "--scenarios"])
        .arg(&scen)
        .arg("--out")
        .arg(&out)
        .arg("--publish")
        .arg(&publish)
        .arg("--allow-dirty")
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("resumed to the case's new end strain"),
        "{}",
        text(&o)
    );
    let second = summary(&run);
    let reason = second["end_reason"].as_str().unwrap();
    assert!(
        reason.starts_with("reached time.end_strain = 0.0008"),
        "{reason}"
    );
    let strain = second["final_strain"].as_f64().unwrap();
    assert!(strain > 0.00075, "ended at {strain}");
    // Continued, not restarted: one curve, its first rows the first run's.
    let steps: Vec<u64> = csv::Reader::from_path(run.join("stress_strain.csv"))
        .unwrap()
        .records()
        .map(|r| r.unwrap()[0].parse().unwrap())
        .collect();
    assert!(
        steps.windows(2).all(|w| w[0] < w[1]),
        "steps not increasing"
    );
    assert!(second["steps"].as_u64().unwrap() > first_steps);
    // The new publish is of a finished run: no marker left.
    assert!(!case.join("short.txt").exists());
    let o = reproduce(&scen, &out, None, &["--list", "reduced_gk_brittle"]);
    assert!(text(&o).contains("finished"), "{}", text(&o));
}

#[test]
fn a_resumed_case_killed_before_its_new_end_is_resumable_not_finished() {
    // Run to an early end, raise the case's end, and kill (SIGKILL, no
    // summary written) the run that goes on once it has checkpointed past
    // the first end: the folder must read as a run under way, and the next
    // `reproduce` go on from the newer checkpoint, not call it finished at
    // the old end.
    let tmp = tempfile::tempdir().unwrap();
    let (scen, scene, mut doc) = small_reduced_brittle(tmp.path());
    doc["time"]["end_strain"] = toml::Value::Float(0.0004);
    std::fs::write(&scene, toml::to_string(&doc).unwrap()).unwrap();
    let out = tmp.path().join("runs");
    let args = ["reduced_gk_brittle", "--checkpoint-every", "50"];
    let o = reproduce(&scen, &out, None, &args);
    assert!(o.status.success(), "{}", text(&o));
    let run = out.join("reduced_gk_brittle");
    let step_of = || gkdem::dem::checkpoint::read(&run.join("checkpoint.bin")).map(|(_, s)| s.step);
    let first = step_of().expect("checkpoint at the first end");

    doc["time"]["end_strain"] = toml::Value::Float(0.004);
    std::fs::write(&scene, toml::to_string(&doc).unwrap()).unwrap();
    let mut child = gkdem()
        .args(["reproduce", "--backend", "cpu", "--quiet", "--scenarios"])
        .arg(&scen)
        .arg("--out")
        .arg(&out)
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn gkdem");
    let t0 = std::time::Instant::now();
    let killed_at = loop {
        if let Ok(step) = step_of() {
            if step > first {
                child.kill().expect("kill");
                break step;
            }
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before it was killed");
        }
        assert!(t0.elapsed().as_secs() < 120, "no new checkpoint in 120 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    child.wait().unwrap();
    let o = reproduce(&scen, &out, None, &["--list", "reduced_gk_brittle"]);
    let list = text(&o);
    assert!(
        list.contains("in progress") && list.contains("resumable") && !list.contains("finished"),
        "{list}"
    );
    let o = reproduce(&scen, &out, None, &args);
    assert!(o.status.success(), "{}", text(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let reason = summary["end_reason"].as_str().unwrap();
    assert!(
        reason.starts_with("reached time.end_strain = 0.004")
            || reason.starts_with("stress fell below"),
        "{reason}"
    );
    assert!(summary["steps"].as_u64().unwrap() > killed_at);
}

#[test]
fn a_rerun_started_over_does_not_replace_a_published_run_that_reached_further() {
    let tmp = tempfile::tempdir().unwrap();
    let (scen, _, _) = small_reduced_brittle(tmp.path());
    let (out, publish) = (tmp.path().join("runs"), tmp.path().join("pub"));
    let o = reproduce(&scen, &out, Some(&publish), &["reduced_gk_brittle"]);
    assert!(o.status.success(), "{}", text(&o));
    let (here, there) = (
        out.join("reduced_gk_brittle"),
        publish.join("results/reduced_gk_brittle"),
    );
    let published_csv = std::fs::read_to_string(there.join("stress_strain.csv")).unwrap();
    let finished_summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(here.join("summary.json")).unwrap()).unwrap();
    // The run here starts over (its checkpoint lost): no summary, and the
    // first half of the curve written so far.
    std::fs::remove_file(here.join("summary.json")).unwrap();
    let lines: Vec<&str> = published_csv.lines().collect();
    assert!(lines.len() > 4, "too short a curve to halve");
    let half = lines[..lines.len() / 2].join("\n") + "\n";
    std::fs::write(here.join("stress_strain.csv"), &half).unwrap();
    let o = reproduce(&scen, &out, Some(&publish), &["--report-only"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("kept the published run"), "{}", text(&o));
    assert!(
        there.join("summary.json").is_file(),
        "the finished run was replaced"
    );
    assert_eq!(
        std::fs::read_to_string(there.join("stress_strain.csv")).unwrap(),
        published_csv
    );
    let report = std::fs::read_to_string(publish.join("RESULTS.md")).unwrap();
    let status = report
        .lines()
        .find(|l| l.starts_with("| [reduced_gk_brittle](#reduced_gk_brittle)"))
        .expect("status row");
    assert!(status.contains("finished"), "{status}");
    // With the published run removed, the one here is published as it is.
    std::fs::remove_dir_all(&there).unwrap();
    let o = reproduce(&scen, &out, Some(&publish), &["--report-only"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!text(&o).contains("kept the published run"), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(there.join("stress_strain.csv")).unwrap(),
        half
    );
    assert!(!there.join("summary.json").exists());
    // The same unfinished run published again is no further along than
    // itself (its summary, written on interruption, ends past its last sample).
    let mut summary = finished_summary;
    let last: f64 = half
        .lines()
        .last()
        .unwrap()
        .split(',')
        .nth(2)
        .unwrap()
        .parse()
        .unwrap();
    summary["final_strain"] = serde_json::json!(last + 1e-6);
    summary["end_reason"] = serde_json::json!("interrupted by a signal at step 12345");
    std::fs::write(here.join("summary.json"), summary.to_string()).unwrap();
    for _ in 0..2 {
        let o = reproduce(&scen, &out, Some(&publish), &["--report-only"]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(!text(&o).contains("kept the published run"), "{}", text(&o));
    }
    assert!(there.join("summary.json").is_file());
}
