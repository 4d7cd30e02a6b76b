//! Broken scene files: each must exit with code 2 and a message that names
//! the offending key, from both `check` and `run`, and never panic.
//! Each file's first line is `# expect-key: <key path>`.

use std::path::Path;
use std::process::Command;

#[test]
fn every_bad_scene_exits_2_naming_the_key() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenes");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("tests/bad_scenes")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 15, "only {} bad scenes", files.len());
    let out = tempfile::tempdir().expect("tempdir");
    for f in &files {
        let text = std::fs::read_to_string(f).expect("read");
        let key = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect-key: "))
            .unwrap_or_else(|| panic!("{}: first line must be `# expect-key: …`", f.display()))
            .trim()
            .to_string();
        for args in [
            vec!["check"],
            vec!["run", "--quiet", "--backend", "cpu", "--out"],
        ] {
            let mut cmd = Command::new(env!("CARGO_BIN_EXE_gkdem"));
            cmd.args(&args);
            if args[0] == "run" {
                cmd.arg(out.path());
            }
            let o = cmd.arg(f).output().expect("spawn gkdem");
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(
                o.status.code(),
                Some(2),
                "{} ({}): exit {:?}, stderr: {stderr}",
                f.display(),
                args[0],
                o.status.code()
            );
            assert!(
                !stderr.contains("panicked"),
                "{}: panicked: {stderr}",
                f.display()
            );
            assert!(
                stderr.contains(&key),
                "{}: message does not name `{key}`: {stderr}",
                f.display()
            );
            assert!(
                stderr.contains(&*f.file_name().expect("name").to_string_lossy()),
                "{}: message does not name the file: {stderr}",
                f.display()
            );
        }
    }
}

#[test]
fn bad_override_values_are_rejected_with_the_key() {
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper/two_particle/gk_brittle.toml");
    for (set, key) in [
        ("loading.velocity=3 MPa", "loading.velocity"),
        ("time.dt=-1e-7", "time.dt"),
        (
            "contacts.mastic_mastic.kelvin.7.modulus=1",
            "contacts.mastic_mastic.kelvin.7",
        ),
        ("time.colour=3", "time.colour"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_gkdem"))
            .args(["check", "--set", set])
            .arg(&scene)
            .output()
            .expect("spawn");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--set {set}: {stderr}");
        assert!(stderr.contains(key), "--set {set}: {stderr}");
    }
}

#[test]
fn a_missing_scene_file_is_an_error_not_a_panic() {
    let o = Command::new(env!("CARGO_BIN_EXE_gkdem"))
        .args(["check", "does/not/exist.toml"])
        .output()
        .expect("spawn");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(0));
    assert!(
        stderr.contains("does/not/exist.toml") && !stderr.contains("panicked"),
        "{stderr}"
    );
}
