//! The scene-file mutation campaign (issue 9): a few hundred mutants of the
//! shipped scenes (fixed seed), each checked with `gkdem check` and the
//! valid ones run with a small step budget. Exit 0 or 2 only — never a
//! panic (101), an abort (134) or a signal — and every exit-2 message names
//! the mutant's file (or, for a bad override, the key).

use std::path::{Path, PathBuf};
use std::process::Command;

use rand::{Rng, SeedableRng};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Scenes small enough to mutate by the hundred (the specimen ones build a
/// specimen of about 1,300 particles at most when valid).
const BASES: [&str; 6] = [
    "scenarios/paper/two_particle/gk_bilinear.toml",
    "scenarios/paper/two_particle/gk_brittle.toml",
    "scenarios/studies/small_notched_gk_bilinear.toml",
    "scenarios/verify/lattice_affine.toml",
    "scenarios/verify/brittle_bond.toml",
    "scenarios/verify/elastic_packing.toml",
];

const MUTANTS: usize = 300;

/// Values put in place of a number: edge cases of every kind.
const NUMBERS: [&str; 22] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "nan",
    "inf",
    "-inf",
    "2.5",
    "123456789",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "0.0",
    "1e20",
    "\"\"",
    "\"abc\"",
    "true",
    "[]",
    "{}",
    "\"2.0 MPa\"",
];

fn mutate(text: &str, rng: &mut rand_chacha::ChaCha8Rng) -> Vec<u8> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    let pick = rng.random_range(0..out.len());
    match rng.random_range(0..10) {
        // Replace a number (bare or inside a quantity string) with an edge case.
        0..=3 => {
            let l = &out[pick];
            let starts: Vec<usize> = l
                .char_indices()
                .filter(|&(i, c)| {
                    c.is_ascii_digit() && (i == 0 || !l.as_bytes()[i - 1].is_ascii_alphanumeric())
                })
                .map(|(i, _)| i)
                .collect();
            if let Some(&s) = starts.get(rng.random_range(0..starts.len().max(1))) {
                let e = l[s..]
                    .find(|c: char| !(c.is_ascii_digit() || ".eE-+".contains(c)))
                    .map_or(l.len(), |k| s + k);
                let inside_string = l[..s].matches('"').count() % 2 == 1;
                let v = NUMBERS[rng.random_range(0..NUMBERS.len())];
                let v = if inside_string {
                    v.trim_matches('"')
                } else {
                    v
                };
                out[pick] = format!("{}{}{}", &l[..s], v, &l[e..]);
            }
        }
        4 => {
            out.remove(pick);
        }
        5 => {
            let l = out[pick].clone();
            out.insert(pick, l);
        }
        6 => {
            // A key renamed or a section header changed.
            out[pick] = out[pick].replacen(|c: char| c.is_ascii_lowercase(), "z", 1);
        }
        7 => {
            // A huge value.
            out[pick] = format!(
                "{} = \"{}\"",
                "scene.description".split('.').nth(1).unwrap_or("x"),
                "w".repeat(3000)
            );
        }
        8 => {
            let j = rng.random_range(0..out.len());
            out.swap(pick, j);
        }
        _ => {
            // Truncation or raw bytes (invalid UTF-8 included).
            let mut b = out.join("\n").into_bytes();
            let at = rng.random_range(0..b.len());
            if rng.random_bool(0.5) {
                b.truncate(at);
            } else {
                b.splice(at..at, [0xff, 0x00, 0xc3, b'"', b'[']);
            }
            return b;
        }
    }
    let mut s = out.join("\n");
    s.push('\n');
    s.into_bytes()
}

/// The run budget of a valid mutant: two-particle runs to their end (at
/// most 2e7 steps, under a second), specimen runs for 300 steps.
fn budget(p: &Path) -> Vec<String> {
    let text = String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    let set = if text.contains("[two_particle]") {
        vec!["time.max_steps=2e7"]
    } else {
        vec![
            "time.steps=300",
            "output.snapshot_every=1000",
            "time.min_steps=1",
        ]
    };
    set.iter()
        .flat_map(|s| ["--set".to_string(), s.to_string()])
        .collect()
}

#[test]
fn mutated_scenes_exit_0_or_2_and_name_the_file() {
    // GKDEM_KEEP_MUTANTS=DIR keeps the mutants for a look.
    let keep = std::env::var_os("GKDEM_KEEP_MUTANTS").map(PathBuf::from);
    let tmp = tempfile::tempdir().expect("tempdir");
    let work_dir = keep.clone().unwrap_or_else(|| tmp.path().to_path_buf());
    std::fs::create_dir_all(&work_dir).expect("mkdir");
    let work = &work_dir;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let mut jobs: Vec<PathBuf> = Vec::new();
    for k in 0..MUTANTS {
        let base = BASES[k % BASES.len()];
        let text = std::fs::read_to_string(root().join(base)).expect("base");
        let bytes = mutate(&text, &mut rng);
        let p = work.join(format!("mutant_{k:03}.toml"));
        std::fs::write(&p, bytes).expect("write");
        jobs.push(p);
    }
    // Two workers: the machine has two cores.
    let results: Vec<(PathBuf, &'static str, Option<i32>, String)> = std::thread::scope(|s| {
        let halves: Vec<_> = jobs
            .chunks(jobs.len().div_ceil(2))
            .map(|chunk| {
                let dir = work.to_path_buf();
                s.spawn(move || {
                    let mut r = Vec::new();
                    for p in chunk {
                        let o = Command::new(env!("CARGO_BIN_EXE_gkdem"))
                            .current_dir(&dir)
                            .arg("check")
                            .arg(p)
                            .output()
                            .expect("spawn");
                        let ok = o.status.code() == Some(0);
                        r.push((
                            p.clone(),
                            "check",
                            o.status.code(),
                            String::from_utf8_lossy(&o.stderr).into_owned(),
                        ));
                        if ok {
                            // Valid mutants also run, on a small budget (a
                            // refusal of the budget is an exit 2 too).
                            let out = dir.join(format!(
                                "{}_out",
                                p.file_stem().unwrap_or_default().to_string_lossy()
                            ));
                            let o = Command::new(env!("CARGO_BIN_EXE_gkdem"))
                                .current_dir(&dir)
                                .args(["run", "--quiet", "--backend", "cpu", "--out"])
                                .arg(&out)
                                .arg(p)
                                .args(budget(p))
                                .output()
                                .expect("spawn");
                            r.push((
                                p.clone(),
                                "run",
                                o.status.code(),
                                String::from_utf8_lossy(&o.stderr).into_owned(),
                            ));
                        }
                    }
                    r
                })
            })
            .collect();
        halves
            .into_iter()
            .flat_map(|h| h.join().expect("worker"))
            .collect()
    });
    let mut tally = std::collections::BTreeMap::<(String, Option<i32>), usize>::new();
    let mut bad = Vec::new();
    for (p, cmd, code, err) in &results {
        *tally.entry((cmd.to_string(), *code)).or_default() += 1;
        let name = p
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        match code {
            Some(0) => {}
            // A run may also fail its stability check (exit 1, said so).
            Some(1) if *cmd == "run" && err.contains("watchdog") => {}
            Some(2) if err.contains(&name) || err.contains("--set") => {}
            _ => bad.push(format!("{cmd} {name}: exit {code:?}: {}", err.trim())),
        }
        if *code == Some(1) {
            eprintln!("{cmd} {name}: {}", err.trim());
        }
    }
    eprintln!("{} mutants: {tally:?}", jobs.len());
    assert!(
        bad.is_empty(),
        "{} bad outcomes:\n{}",
        bad.len(),
        bad.join("\n")
    );
    // The campaign must exercise both outcomes.
    assert!(tally.keys().any(|(c, k)| c == "check" && *k == Some(0)));
    assert!(tally.keys().any(|(c, k)| c == "check" && *k == Some(2)));
}
