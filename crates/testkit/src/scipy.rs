//! The scipy checks: a script of `tests/stats/` run with the pinned venv's
//! Python (`target/stats-venv`, made by `.ci/run`; `STATS_PYTHON` names
//! another), which recomputes figures the service reported and fails at
//! the first that differs.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository's root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn python() -> Option<PathBuf> {
    let from_env = std::env::var_os("STATS_PYTHON").map(PathBuf::from);
    let venv = root().join("target/stats-venv/bin/python");
    from_env.or_else(|| venv.exists().then_some(venv))
}

/// Runs `tests/stats/{script}` on `files`, asserting that it passes; its
/// report. Without the venv: under `CI` a failure, elsewhere a loud skip
/// (`None`).
pub fn check(script: &str, files: &[&Path]) -> Option<String> {
    let Some(python) = python() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "no scipy venv: .ci/run makes target/stats-venv"
        );
        eprintln!("SKIPPED: no scipy venv (make it with .ci/run, or set STATS_PYTHON)");
        return None;
    };
    let out = Command::new(python)
        .arg(root().join("tests/stats").join(script))
        .args(files)
        .output()
        .expect("the venv's Python runs");
    let report = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{script}: {report}");
    eprintln!("{}", report.trim());
    Some(report)
}
