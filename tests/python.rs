//! The Python package's pytest suite (`python/tests/`), run against the
//! wheel that `.ci/run` built and installed in a fresh virtual environment
//! (`GKDEM_PYTHON` names its interpreter), with this checkout's `gkdem`
//! binary for the comparisons against the command line. Without
//! `GKDEM_PYTHON` it prints `skipped` and passes, as the GPU and Slurm
//! tests do; with `GKDEM_REQUIRE_PYTHON=1` (CI) a missing interpreter fails.

use std::process::Command;

#[test]
fn the_python_package_passes_its_pytest_suite() {
    let Some(python) = std::env::var_os("GKDEM_PYTHON") else {
        assert!(
            std::env::var_os("GKDEM_REQUIRE_PYTHON").is_none(),
            "GKDEM_REQUIRE_PYTHON is set but GKDEM_PYTHON is not: .ci/run builds the wheel and sets both"
        );
        eprintln!("skipped: GKDEM_PYTHON is not set (a Python with the gkdem wheel installed; see .ci/run)");
        return;
    };
    let root = env!("CARGO_MANIFEST_DIR");
    let out = Command::new(&python)
        .args([
            "-m",
            "pytest",
            "python/tests",
            "-q",
            "-p",
            "no:cacheprovider",
        ])
        .current_dir(root)
        .env("GKDEM_BIN", env!("CARGO_BIN_EXE_gkdem"))
        // No bytecode files in the checkout.
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .expect("start the Python interpreter named by GKDEM_PYTHON");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "pytest failed:\n{text}");
    // The summary line, e.g. "72 passed in 95.1s", in the test's output.
    eprintln!("{}", text.lines().last().unwrap_or_default());
}
