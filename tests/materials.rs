//! Materials in scenes: a material file gives the contacts the same GK
//! parameters as the units written directly, a shift law moves every
//! time by a_T and nothing else, the resolved scene carries the material
//! itself, and what cannot be run at the asked temperature exits 2.

#[path = "common/cli.rs"]
mod common;

use std::path::{Path, PathBuf};

use common::{gkdem, stderr};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The two-particle GK-Bilinear scene with its mastic as `material` (a
/// TOML value: a path string or an inline table) and extra lines.
fn scene_with(dir: &Path, material: &str, extra: &str) -> PathBuf {
    let text = format!(
        r#"[scene]
name = "material_test"
[two_particle]
diameter = "2.0 mm"
contact_area = "sphere_cross_section"
[time]
dt = "5.69e-7 s"
end_strain = 0.002
[loading]
velocity = "2.0e-5 m/s"
{extra}
[contacts.mastic_mastic]
law = "gk_bilinear"
adjustment = 1.0
shear_ratio = 0.0
material = {material}
tensile_strength = "2.0 MPa"
fracture_energy_mode_i = "0.067 N/mm"
"#
    );
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn table8_file() -> String {
    format!(
        "\"{}\"",
        root()
            .join("scenarios/materials/paper_table8_mastic.toml")
            .display()
    )
}

/// Table 8 inline with a WLF law (C1 = 19, C2 = 92 K: a typical binder's).
const TABLE8_WLF: &str = r#"{ reference_temperature = "15 °C", shift = { law = "wlf", c1 = 19.0, c2 = 92.0 }, maxwell = { modulus = "3.12e6 kPa", viscosity = "3.14e5 kPa*s" }, kelvin = [ { modulus = "1.90e5 kPa", viscosity = "6.71e6 kPa*s" }, { modulus = "8.00e5 kPa", viscosity = "4.27e6 kPa*s" }, { modulus = "2.15e7 kPa", viscosity = "8.36e5 kPa*s" } ] }"#;

fn direct_table8() -> gkdem::law::GkParameters {
    let sc = gkdem::scene::load(
        &root().join("scenarios/studies/small_notched_gk_bilinear.toml"),
        &[],
    )
    .unwrap();
    sc.contacts.mastic_mastic.unwrap().gk
}

#[test]
fn a_material_file_gives_the_units_written_directly() {
    let dir = tempfile::tempdir().unwrap();
    let (sc, text) =
        gkdem::scene::load_with_toml(&scene_with(dir.path(), &table8_file(), ""), &[]).unwrap();
    let mm = sc.contacts.mastic_mastic.unwrap();
    assert_eq!(mm.gk, direct_table8());
    let at = mm.material.unwrap();
    assert_eq!((at.shift_factor, at.form.as_str()), (1.0, "gk"));
    assert!((at.temperature_k - 288.15).abs() < 1e-12);
    // The resolved scene holds the material itself: it loads without the file.
    assert!(text.contains("reference_temperature"), "{text}");
    let elsewhere = tempfile::tempdir().unwrap();
    let copy = elsewhere.path().join("scene.resolved.toml");
    std::fs::write(&copy, &text).unwrap();
    let again = gkdem::scene::load(&copy, &[]).unwrap();
    assert_eq!(again.contacts.mastic_mastic.unwrap().gk, direct_table8());
}

#[test]
fn a_shift_law_scales_every_viscosity_by_a_t_and_no_modulus() {
    let dir = tempfile::tempdir().unwrap();
    let sc = gkdem::scene::load(
        &scene_with(dir.path(), TABLE8_WLF, "temperature = \"25 °C\""),
        &[],
    )
    .unwrap();
    let mm = sc.contacts.mastic_mastic.unwrap();
    let at = mm.material.clone().unwrap();
    // log a_T = −19·10/(92 + 10).
    let a_t = 10f64.powf(-19.0 * 10.0 / 102.0);
    assert!(
        (at.shift_factor / a_t - 1.0).abs() < 1e-12,
        "{}",
        at.shift_factor
    );
    assert_eq!(sc.temperature_k, Some(298.15));
    let (d, g) = (direct_table8(), mm.gk);
    assert_eq!(g.maxwell_modulus, d.maxwell_modulus);
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(
            g.maxwell_viscosity.unwrap(),
            d.maxwell_viscosity.unwrap() * a_t
        ) < 1e-14
    );
    for i in 0..3 {
        assert_eq!(g.kelvin[i].modulus, d.kelvin[i].modulus);
        assert!(rel(g.kelvin[i].viscosity, d.kelvin[i].viscosity * a_t) < 1e-14);
    }
}

#[test]
fn a_relaxation_series_becomes_its_chain() {
    let dir = tempfile::tempdir().unwrap();
    let m = r#"{ reference_temperature = "15 °C", relaxation = { moduli = ["2.0 GPa", "0.6 GPa", "0.15 GPa", "20 MPa"], times = ["1 ms", "50 ms", "2 s", "80 s"] } }"#;
    let sc = gkdem::scene::load(&scene_with(dir.path(), m, ""), &[]).unwrap();
    let gk = sc.contacts.mastic_mastic.unwrap().gk;
    // E_m = Σ E_i (the glassy modulus), C_m = Σ E_i ρ_i, 3 Kelvin units.
    assert!((gk.maxwell_modulus / 2.77e9 - 1.0).abs() < 1e-12);
    let c = 2.0e9 * 1e-3 + 0.6e9 * 0.05 + 0.15e9 * 2.0 + 20e6 * 80.0;
    assert!((gk.maxwell_viscosity.unwrap() / c - 1.0).abs() < 1e-12);
    assert_eq!(gk.n_kelvin, 3);
}

#[test]
fn what_cannot_run_at_the_asked_temperature_exits_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let direct =
        std::fs::read_to_string(root().join("scenarios/paper/two_particle/gk_bilinear.toml"))
            .unwrap()
            .replace(
                "velocity = \"2.0e-5 m/s\"",
                "velocity = \"2.0e-5 m/s\"\ntemperature = \"25 °C\"",
            );
    let direct_path = dir.path().join("direct.toml");
    std::fs::write(&direct_path, direct).unwrap();
    let cases: Vec<(PathBuf, &str)> = vec![
        // No shift law and another temperature.
        (
            scene_with(dir.path(), &table8_file(), "temperature = \"25 °C\""),
            "contacts.mastic_mastic.material",
        ),
        (direct_path, "contacts.mastic_mastic.maxwell"),
    ];
    for (p, key) in cases {
        let o = gkdem().args(["check", "--quiet"]).arg(&p).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(key), "{key}: {}", stderr(&o));
    }
    for (m, extra, key) in [
        // A bare 25 is 25 K.
        (TABLE8_WLF, "temperature = 25", "loading.temperature"),
        (TABLE8_WLF, "temperature = \"25 F\"", "temperature"),
        // WLF at or below T_ref − C2 has no value.
        (
            r#"{ reference_temperature = "15 °C", shift = { law = "wlf", c1 = 19.0, c2 = 30.0 }, maxwell = { modulus = "1 GPa" } }"#,
            "temperature = \"-20 °C\"",
            "contacts.mastic_mastic.material.shift",
        ),
        (
            r#"{ reference_temperature = "15 °C", relaxation = { long_time_modulus = "1 MPa", moduli = ["1 GPa"], times = ["1 s"] } }"#,
            "",
            "contacts.mastic_mastic.material.relaxation",
        ),
        (
            r#"{ reference_temperature = "15 °C", maxwell = { modulus = "-1 GPa" } }"#,
            "",
            "contacts.mastic_mastic.material.maxwell.modulus",
        ),
        (
            r#"{ reference_temperature = "15 °C", shift = { law = "wlf", c1 = 19.0 }, maxwell = { modulus = "1 GPa" } }"#,
            "",
            "contacts.mastic_mastic.material.shift.c2",
        ),
        (
            "\"no/such/material.toml\"",
            "",
            "contacts.mastic_mastic.material",
        ),
    ] {
        let p = scene_with(dir.path(), m, extra);
        let o = gkdem().args(["check", "--quiet"]).arg(&p).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{m} {extra}: {}", stderr(&o));
        assert!(stderr(&o).contains(key), "{key}: {}", stderr(&o));
    }
}

#[test]
fn the_summary_records_the_temperature_and_the_shift() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_with(dir.path(), TABLE8_WLF, "temperature = \"5 °C\"");
    let out = dir.path().join("run");
    let o = gkdem()
        .args(["run", "--quiet", "--backend", "cpu", "--out"])
        .arg(&out)
        .arg(&scene)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["temperature_k"].as_f64(), Some(278.15));
    let m = &s["materials"]["mastic_mastic"];
    assert_eq!(m["shift_law"].as_str(), Some("wlf"));
    let a_t = 10f64.powf(19.0 * 10.0 / 82.0);
    assert!((m["shift_factor"].as_f64().unwrap() / a_t - 1.0).abs() < 1e-12);
}

#[test]
fn material_show_writes_the_response_at_each_temperature() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.toml");
    std::fs::write(
        &m,
        format!(
            "[material]\nname = \"demo\"\n{}",
            TABLE8_WLF
                .trim_start_matches("{ ")
                .trim_end_matches(" }")
                .replace(", shift", "\nshift")
                .replace(", maxwell", "\nmaxwell")
                .replace(", kelvin", "\nkelvin")
        ),
    )
    .unwrap();
    let out = dir.path().join("show");
    let o = gkdem()
        .args([
            "material",
            "show",
            "--temperature",
            "5C",
            "--temperature",
            "25 °C",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .arg(&m)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("material.csv")).unwrap();
    // Colder is stiffer: at the lowest frequency shown, |E*| at 5 °C is
    // over ten times 25 °C's (a_T(5 °C)/a_T(25 °C) ≈ 1.5e4).
    let first = |label: &str| -> f64 {
        csv.lines()
            .find(|l| l.starts_with(label) && l.contains("dynamic_modulus"))
            .and_then(|l| l.rsplit(',').next())
            .and_then(|v| v.parse().ok())
            .unwrap()
    };
    assert!(first("5.00 °C") > 10.0 * first("25.00 °C"));
    assert!(out.join("material.png").is_file() && out.join("material.md").is_file());
    let o = gkdem()
        .args(["material", "show", "--temperature", "25C"])
        .arg(root().join("scenarios/materials/paper_table8_mastic.toml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no [shift] law"), "{}", stderr(&o));
}

/// AASHTO T 342's grid from a known chain and WLF (C1 = 19, C2 = 92 K
/// about 21 °C), written as a CSV with units in the header.
fn synthetic_csv(dir: &Path) -> PathBuf {
    use gkdem::law::KelvinUnit;
    let unit = |e: f64, l: f64| KelvinUnit {
        modulus: e,
        viscosity: e * l,
    };
    let chain = gkdem::material::GkChain {
        maxwell_modulus: 30e9,
        maxwell_viscosity: Some(2e9),
        kelvin: vec![unit(8e9, 1e-3), unit(2e9, 0.1), unit(0.3e9, 10.0)],
    };
    let wlf = gkdem::material::ShiftLaw::Wlf { c1: 19.0, c2: 92.0 };
    let mut csv = String::from(
        "# synthetic\ntemperature [°C],frequency [Hz],dynamic_modulus [MPa],phase_angle [deg]\n",
    );
    for t in [-10.0, 4.4, 21.0, 37.8, 54.4] {
        let a_t = wlf.shift(t + 273.15, 294.15).unwrap();
        for f in [25.0, 10.0, 5.0, 1.0, 0.5, 0.1] {
            let (e, phi) = chain.dynamic_modulus(2.0 * std::f64::consts::PI * f * a_t);
            csv.push_str(&format!("{t},{f},{:e},{:e}\n", e / 1e6, phi.to_degrees()));
        }
    }
    let p = dir.join("synthetic.csv");
    std::fs::write(&p, csv).unwrap();
    p
}

#[test]
fn material_fit_writes_a_material_a_scene_can_use() {
    let dir = tempfile::tempdir().unwrap();
    let data = synthetic_csv(dir.path());
    let out = dir.path().join("fit");
    let o = gkdem()
        .args([
            "material",
            "fit",
            "--reference-temperature",
            "21 °C",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .arg(&data)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let m = gkdem::material::Material::load(&out.join("material.toml")).unwrap();
    // The data's own chain comes back (a 3-unit chain fits a 3-unit chain).
    assert!(
        (m.chain.maxwell_modulus / 30e9 - 1.0).abs() < 1e-3,
        "{:?}",
        m.chain
    );
    let md = std::fs::read_to_string(out.join("fit.md")).unwrap();
    assert!(md.contains("Residuals by temperature") && out.join("fit.png").is_file());
    // And a scene runs it at another temperature.
    let scene = scene_with(
        dir.path(),
        &format!("\"{}\"", out.join("material.toml").display()),
        "temperature = \"30 °C\"",
    );
    let o = gkdem()
        .args(["check", "--quiet"])
        .arg(&scene)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    // The fitted chain's response in a run (the two-particle pull at
    // 30 °C) against the true chain's, sample by sample (a Maxwell
    // viscosity 5 % off gives 3.4e-2 of the peak: tried).
    let truth = r#"{ reference_temperature = "21 °C", shift = { law = "wlf", c1 = 19.0, c2 = 92.0 }, maxwell = { modulus = "30e9 Pa", viscosity = "2e9 Pa*s" }, kelvin = [ { modulus = "8e9 Pa", viscosity = "8e6 Pa*s" }, { modulus = "2e9 Pa", viscosity = "2e8 Pa*s" }, { modulus = "0.3e9 Pa", viscosity = "3e9 Pa*s" } ] }"#;
    let curve = |material: &str, name: &str| -> Vec<f64> {
        let d = dir.path().join(name);
        std::fs::create_dir_all(&d).unwrap();
        let scene = scene_with(&d, material, "temperature = \"30 °C\"");
        let run = d.join("run");
        let o = gkdem()
            .args(["run", "--quiet", "--backend", "cpu", "--out"])
            .arg(&run)
            .arg(&scene)
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let mut r = csv::Reader::from_path(run.join("stress_strain.csv")).unwrap();
        r.records()
            .map(|x| x.unwrap()[2].parse().unwrap())
            .collect()
    };
    let fitted = curve(
        &format!("\"{}\"", out.join("material.toml").display()),
        "fitted",
    );
    let true_curve = curve(truth, "true");
    assert_eq!(fitted.len(), true_curve.len());
    let peak = true_curve.iter().copied().fold(0.0, f64::max);
    let worst = fitted
        .iter()
        .zip(&true_curve)
        .map(|(a, b)| (a - b).abs() / peak)
        .fold(0.0, f64::max);
    eprintln!("fitted against true chain in a run: worst {worst:.2e} of the peak {peak:.4e} Pa");
    assert!(worst < 0.01, "{worst}");
    // Bad data and options exit 2 with the reason.
    let bad = dir.path().join("bad.csv");
    std::fs::write(
        &bad,
        "temperature [°C],frequency [Hz],dynamic_modulus [MPa],phase_angle [deg]\n21,1,100,30\n21,5,150,28\n21,10,200,25\n",
    )
    .unwrap();
    for (args, says) in [
        (
            vec!["material", "fit", bad.to_str().unwrap()],
            "at least two",
        ),
        (
            vec!["material", "fit", "--units", "9", data.to_str().unwrap()],
            "--units 9",
        ),
        (
            vec![
                "material",
                "fit",
                "--max-residual=0",
                data.to_str().unwrap(),
            ],
            "--max-residual",
        ),
        (vec!["material", "fit", "/no/such.csv"], "no such file"),
        (
            vec![
                "material",
                "fit",
                "--max-residual",
                "5",
                data.to_str().unwrap(),
            ],
            "a fraction between 0 and 1",
        ),
    ] {
        let o = gkdem().args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{says}: {}", stderr(&o));
    }
}

#[test]
fn shift_laws_that_stiffen_on_heating_and_bare_reference_temperatures_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let chain = r#"maxwell = { modulus = "1 GPa", viscosity = "1e8 Pa*s" }"#;
    for (m, extra, says) in [
        (
            format!(
                r#"{{ reference_temperature = "15 °C", shift = {{ law = "wlf", c1 = -19.0, c2 = 92.0 }}, {chain} }}"#
            ),
            "temperature = \"25 °C\"",
            "material.shift.c1",
        ),
        (
            format!(
                r#"{{ reference_temperature = "15 °C", shift = {{ law = "polynomial", coefficients = [0.1] }}, {chain} }}"#
            ),
            "temperature = \"25 °C\"",
            "stiffer as it warms",
        ),
        (
            format!(r#"{{ reference_temperature = 15, {chain} }}"#),
            "",
            "material.reference_temperature",
        ),
        (
            format!(
                r#"{{ reference_temperature = "15 °C", shift = {{ law = "polynomial", coefficients = [-40.0] }}, {chain} }}"#
            ),
            "temperature = \"25 °C\"",
            "beyond 30 decades",
        ),
    ] {
        let p = scene_with(dir.path(), &m, extra);
        let o = gkdem().args(["check", "--quiet"]).arg(&p).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{m}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{says}: {}", stderr(&o));
    }
    // `material show` at a bare 25 (K) is refused at once (it hung before).
    let o = gkdem()
        .args(["material", "show", "--temperature", "25"])
        .arg(root().join("scenarios/materials/paper_table8_mastic.toml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("outside −60…+100 °C"), "{}", stderr(&o));
}

/// A strength given by temperature is read at `loading.temperature`,
/// linearly between rows (10 °C: halfway from 2.5 MPa at 5 °C to 2.05 MPa
/// at 15 °C), recorded in summary.json, and the two-particle contact
/// breaks at it. The peak contact stress is just under σ_t, not at it:
/// damage starts at u_max = F_max/k_m (SPEC §5.2), and the Kelvin units'
/// creep leaves the force short of F_max there (0.2 % at 10 °C).
#[test]
fn a_strength_by_temperature_is_read_at_the_scene_temperature() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_with(dir.path(), TABLE8_WLF, "temperature = \"10 °C\"");
    let text = std::fs::read_to_string(&scene).unwrap().replace(
        "tensile_strength = \"2.0 MPa\"",
        "tensile_strength = { \"25 °C\" = \"1.6 MPa\", \"5 °C\" = \"2.5 MPa\", \"15 °C\" = \"2.05 MPa\" }",
    );
    std::fs::write(&scene, text).unwrap();
    let want = 0.5 * (2.5e6 + 2.05e6);
    let sc = gkdem::scene::load(&scene, &[]).unwrap();
    let read = sc.contacts.mastic_mastic.unwrap().strength.unwrap().tensile;
    assert!((read / want - 1.0).abs() < 1e-12, "{read}");
    // The summary of a run of the scene with `sets`.
    let run = |name: &str, sets: &[&str]| -> serde_json::Value {
        let out = dir.path().join(name);
        let mut cmd = gkdem();
        cmd.args([
            "run",
            "--quiet",
            "--backend",
            "cpu",
            "--set",
            "time.end_strain=0.004",
        ]);
        for s in sets {
            cmd.args(["--set", s]);
        }
        let o = cmd.arg("--out").arg(&out).arg(&scene).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
    };
    let s = run("run", &[]);
    let rec = s["at_temperature"]["mastic_mastic"]["tensile_strength"]
        .as_f64()
        .unwrap();
    assert!((rec / want - 1.0).abs() < 1e-12, "{rec}");
    let peak = s["peak_stress_pa"].as_f64().unwrap();
    let under = |peak: f64, want: f64| peak <= want * (1.0 + 1e-9) && peak > 0.97 * want;
    assert!(under(peak, want), "peak {peak} against σ_t {want}");
    // The same scene at 12.5 °C, three quarters of the way from 5 to
    // 15 °C. (At 20 °C this rate never breaks it: the Maxwell dashpot's
    // flow stress η·a_T·ε̇ = 0.33 MPa is below any σ_t of the table.)
    let s = run("run12", &["loading.temperature=\"12.5 °C\""]);
    let peak = s["peak_stress_pa"].as_f64().unwrap();
    let want = 2.5e6 + 0.75 * (2.05e6 - 2.5e6);
    assert!(under(peak, want), "peak {peak} against σ_t {want}");
}
