//! Values no material has (issue 36, item 7): each is refused by `gkdem
//! check` and `gkdem run` with exit 2, naming the key, the value's range
//! with its unit; `scene.allow_out_of_range` turns the refusal into a
//! warning that `check` prints and `summary.json` keeps.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const TWO_PARTICLE: &str = "scenarios/paper/two_particle/gk_bilinear.toml";
const NOTCHED: &str = "scenarios/studies/small_notched_gk_bilinear.toml";
const LATTICE: &str = "scenarios/verify/lattice_affine.toml";

fn scene(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn gkdem(args: &[&str], file: &Path, set: &[String]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_gkdem"));
    c.args(args).arg(file);
    for s in set {
        c.args(["--set", s]);
    }
    c.output().expect("spawn gkdem")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A reproducer: the scene, its `--set` overrides (the implausible value
/// first), the key refused and the range its message must show.
struct Case {
    file: &'static str,
    set: &'static [&'static str],
    key: &'static str,
    range: &'static str,
}

const CASES: &[Case] = &[
    // A subnormal δ: the peak came out as 0 Pa.
    Case {
        file: TWO_PARTICLE,
        set: &["contacts.mastic_mastic.adjustment=1e-320"],
        key: "contacts.mastic_mastic.adjustment",
        range: "0.001 to 1e3",
    },
    Case {
        file: TWO_PARTICLE,
        set: &["contacts.mastic_mastic.maxwell.modulus=\"1e-300 kPa\""],
        key: "contacts.mastic_mastic.maxwell.modulus",
        range: "1e3 Pa to 1e12 Pa",
    },
    Case {
        file: TWO_PARTICLE,
        set: &["contacts.mastic_mastic.maxwell.modulus=\"1e300 kPa\""],
        key: "contacts.mastic_mastic.maxwell.modulus",
        range: "1e3 Pa to 1e12 Pa",
    },
    Case {
        file: TWO_PARTICLE,
        set: &["contacts.mastic_mastic.tensile_strength=1e-30"],
        key: "contacts.mastic_mastic.tensile_strength",
        range: "1e3 Pa to 1e9 Pa",
    },
    Case {
        file: TWO_PARTICLE,
        set: &["contacts.mastic_mastic.kelvin.0.viscosity=\"1e30 Pa*s\""],
        key: "contacts.mastic_mastic.kelvin[0].viscosity",
        range: "0.001 Pa·s to 1e16 Pa·s",
    },
    Case {
        file: TWO_PARTICLE,
        set: &["contacts.mastic_mastic.fracture_energy_mode_i=\"1e-9 N/mm\""],
        key: "contacts.mastic_mastic.fracture_energy_mode_i",
        range: "0.001 J/m² to 1e6 J/m²",
    },
    // 1e6 m/s, with a Δt short enough that the run is not refused for
    // its step count first.
    Case {
        file: TWO_PARTICLE,
        set: &[
            "loading.velocity=\"1e6 m/s\"",
            "time.dt=\"1e-11 s\"",
            "time.min_steps=1",
        ],
        key: "loading.velocity",
        range: "1e-9 m/s to 1e4 m/s",
    },
    Case {
        file: NOTCHED,
        set: &["dynamics.mastic_density=1e-5"],
        key: "dynamics.mastic_density",
        range: "100 kg/m³ to 2.5e4 kg/m³",
    },
    Case {
        file: NOTCHED,
        set: &["contacts.mastic_mastic.cohesion=\"1e12 MPa\""],
        key: "contacts.mastic_mastic.cohesion",
        range: "1e3 Pa to 1e9 Pa",
    },
    Case {
        file: NOTCHED,
        set: &["contacts.mastic_mastic.friction=1e8"],
        key: "contacts.mastic_mastic.friction",
        range: "0 to 10",
    },
    Case {
        file: NOTCHED,
        set: &["specimen.notch_depth=\"1e-20 m\""],
        key: "specimen.notch_depth",
        range: "1e-6 m to 10 m",
    },
    // Each lattice particle weighs nothing; Δt is then beyond Δt_c too.
    Case {
        file: LATTICE,
        set: &[
            "dynamics.mastic_density=1e-5",
            "time.allow_unstable_dt=true",
        ],
        key: "dynamics.mastic_density",
        range: "100 kg/m³ to 2.5e4 kg/m³",
    },
];

fn overrides(c: &Case) -> Vec<String> {
    c.set.iter().map(|s| s.to_string()).collect()
}

#[test]
fn implausible_values_are_refused_naming_the_key_and_the_range() {
    for c in CASES {
        let set = overrides(c);
        let out = tempfile::tempdir().expect("tempdir");
        for args in [
            vec!["check"],
            vec!["run", "--quiet", "--backend", "cpu", "--out"],
        ] {
            let mut args: Vec<&str> = args;
            let dir = out.path().to_string_lossy().into_owned();
            if args[0] == "run" {
                args.push(&dir);
            }
            let o = gkdem(&args, &scene(c.file), &set);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{} {:?}: {err}", args[0], c.set);
            assert!(err.contains(&format!("`{}`", c.key)), "{:?}: {err}", c.set);
            assert!(
                err.contains(c.range),
                "{:?}: no `{}` in {err}",
                c.set,
                c.range
            );
            assert!(err.contains(" is not a plausible "), "{:?}: {err}", c.set);
            assert!(
                err.contains("scene.allow_out_of_range"),
                "{:?}: {err}",
                c.set
            );
            assert!(!err.contains("panicked"), "{:?}: {err}", c.set);
        }
    }
}

#[test]
fn an_allowed_implausible_value_is_a_warning() {
    for c in CASES {
        // `check` would generate this specimen: the two-particle and
        // lattice scenes check in milliseconds.
        if c.file == NOTCHED {
            continue;
        }
        // The key as the message names it, or in `--set` form: both work.
        let allow = format!("scene.allow_out_of_range=[\"{}\"]", c.key);
        let mut set = overrides(c);
        set.push(allow);
        let o = gkdem(&["check"], &scene(c.file), &set);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{:?}: {err}", c.set);
        assert!(
            err.contains(&format!("warning: {}: ", c.key)) && err.contains(c.range),
            "{:?}: {err}",
            c.set
        );
    }
}

#[test]
fn a_prefix_or_the_set_form_allows_and_another_key_does_not() {
    let tp = scene(TWO_PARTICLE);
    let bad = "contacts.mastic_mastic.kelvin.0.viscosity=\"1e30 Pa*s\"".to_string();
    for (allow, code) in [
        ("[\"contacts.mastic_mastic\"]", 0),
        ("[\"contacts.mastic_mastic.kelvin.0.viscosity\"]", 0),
        ("[\"contacts.mastic_mastic.kelvin\"]", 0),
        ("[\"contacts.mastic_mastic.kelvin.1\"]", 2),
        ("[\"contacts.mastic\"]", 2),
        ("[\"contacts.mastic_mastic.maxwell\"]", 2),
        ("[\"\"]", 2),
    ] {
        let o = gkdem(
            &["check"],
            &tp,
            &[bad.clone(), format!("scene.allow_out_of_range={allow}")],
        );
        assert_eq!(o.status.code(), Some(code), "{allow}: {}", stderr(&o));
    }
    // Two implausible values, one allowed: the other is still refused.
    let o = gkdem(
        &["check"],
        &tp,
        &[
            bad,
            "contacts.mastic_mastic.tensile_strength=1e-30".into(),
            "scene.allow_out_of_range=[\"contacts.mastic_mastic.kelvin\"]".into(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`contacts.mastic_mastic.tensile_strength`"));
}

#[test]
fn the_warning_reaches_the_summary() {
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().to_string_lossy().into_owned();
    let o = gkdem(
        &["run", "--quiet", "--backend", "cpu", "--out", &dir],
        &scene(TWO_PARTICLE),
        &[
            "contacts.mastic_mastic.tensile_strength=\"100 Pa\"".into(),
            "scene.allow_out_of_range=[\"contacts.mastic_mastic.tensile_strength\"]".into(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.path().join("summary.json")).expect("summary.json");
    let summary: serde_json::Value = serde_json::from_str(&text).expect("json");
    let warnings = summary["warnings"].to_string();
    assert!(
        warnings.contains(
            "contacts.mastic_mastic.tensile_strength: 100 Pa is not a plausible strength"
        ),
        "{warnings}"
    );
    // And the scene as run keeps the allowance.
    let resolved =
        std::fs::read_to_string(out.path().join("scene.resolved.toml")).expect("resolved");
    assert!(resolved.contains("allow_out_of_range"), "{resolved}");
}

#[test]
fn every_range_holds_the_paper_values_and_the_defaults() {
    use gkdem::scene::ranges;
    for (r, v) in [
        (ranges::MODULUS, 1.9e8),
        (ranges::MODULUS, 61e9),
        (ranges::VISCOSITY, 1.9e8),
        (ranges::VISCOSITY, 2.5e10),
        (ranges::STRENGTH, 1e6),
        (ranges::STRENGTH, 48.96e6),
        (ranges::FRACTURE_ENERGY, 33.0),
        (ranges::FRACTURE_ENERGY, 56_440.0),
        (ranges::DENSITY, 2200.0),
        (ranges::DENSITY, 2650.0),
        (ranges::ADJUSTMENT, 3.15),
        (ranges::SHEAR_RATIO, 0.1),
        (ranges::FRICTION, 0.5),
        (ranges::MASS_SCALING, 512.0),
        (ranges::VELOCITY, 2e-5),
        (ranges::VELOCITY, 1200.0),
        (ranges::TIME_STEP, 1e-9),
        (ranges::TIME_STEP, 6.032e-6),
        (ranges::PARTICLE_SIZE, 1.5e-3),
        (ranges::PARTICLE_SIZE, 12.5e-3),
        (ranges::SPECIMEN_SIZE, 2e-3),
        (ranges::SPECIMEN_SIZE, 80e-3),
        (ranges::NOTCH_SIZE, 8e-3),
        (ranges::VOLUME, 61_305.9e-9),
    ] {
        assert!(r.contains(v), "{} {v}", r.quantity);
    }
}

/// Every `.toml` under `dir`, recursively.
fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("read dir").flatten() {
        let p = e.path();
        if p.is_dir() {
            toml_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

/// Every shipped scene, study, sweep (each variant of them) and calibration, and every
/// scene a documented run ran (`docs/results/*/scene.resolved.toml`),
/// lies within the ranges.
#[test]
fn every_shipped_and_documented_scene_is_within_the_ranges() {
    let mut files = Vec::new();
    toml_files(&scene("scenarios"), &mut files);
    let shipped = files.len();
    let results = scene("docs/results");
    if results.is_dir() {
        toml_files(&results, &mut files);
    }
    files.retain(|p| !p.ends_with("Cargo.toml"));
    assert!(shipped >= 20, "only {shipped} scenario files");
    for p in &files {
        let text = std::fs::read_to_string(p).expect("read");
        let value: toml::Table = text.parse().expect("TOML");
        if value.contains_key("case") {
            // The reproduce catalogue: every case's file is a shipped one.
            let cases = gkdem::study::cases::parse(&text, &p.display().to_string())
                .unwrap_or_else(|e| panic!("{e}"));
            for c in &cases {
                assert!(
                    scene("scenarios").join(&c.file).is_file(),
                    "{}: {}",
                    c.id,
                    c.file
                );
            }
        } else if value.contains_key("material") {
            let m = gkdem::material::Material::load(p).unwrap_or_else(|e| panic!("{e}"));
            let ch = &m.chain;
            let moduli =
                std::iter::once(ch.maxwell_modulus).chain(ch.kelvin.iter().map(|k| k.modulus));
            for e in moduli {
                assert!(
                    gkdem::scene::ranges::MODULUS.contains(e),
                    "{}: {e}",
                    p.display()
                );
            }
            let viscosities = ch
                .maxwell_viscosity
                .into_iter()
                .chain(ch.kelvin.iter().map(|k| k.viscosity));
            for c in viscosities {
                assert!(
                    gkdem::scene::ranges::VISCOSITY.contains(c),
                    "{}: {c}",
                    p.display()
                );
            }
        } else if value.contains_key("calibration") {
            // Checks the base scene at the start and at both bounds.
            let c = gkdem::calibrate::load(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(!c.parameters.is_empty());
        } else if value.contains_key("sweep") || value.contains_key("study") {
            let sw = gkdem::study::sweep::load(p, &[])
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(!sw.variants.is_empty());
        } else {
            let sc = gkdem::scene::load(p, &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(sc.out_of_range.is_empty(), "{}", p.display());
        }
    }
}
