//! The Python client (`python/`, package `horizon_client`) against the real
//! binaries: its ctypes mirrors against `horizon messages --json`, and, with
//! live sets of real processes, every state seen at 1 kHz with consecutive
//! sequence numbers, an obstacle published from Python avoided and a goal
//! sent from Python reached (see
//! python/tests/test_live.py for how each is judged without timing).
//!
//! The package and its pinned dependencies (PyPI iceoryx2==0.10.0, numpy,
//! pytest) are installed into a virtual environment at
//! `target/python-venv`, created on first use and reused. Without python3,
//! its venv module or PyPI, the test SKIPs loudly on stderr — except under
//! CI (`CI` or `HORIZON_REQUIRE_PYTHON` set; .ci/run sets the latter),
//! where it fails: CI installs python3-venv (ops/install-deps.sh) and must
//! really run it.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{repo, target_dir};

/// Skips with a loud message, or fails under CI.
fn skip(why: &str) {
    if std::env::var_os("CI").is_some() || std::env::var_os("HORIZON_REQUIRE_PYTHON").is_some() {
        panic!("the Python tests cannot run under CI: {why}");
    }
    eprintln!("\n==== SKIP tests/tests/python.rs: {why} ====\n==== the Python client was NOT tested ====\n");
}

fn venv_python(venv: &Path) -> PathBuf {
    venv.join("bin").join("python")
}

/// The venv with the package installed, or why there is none.
fn prepare() -> Result<PathBuf, String> {
    let venv = target_dir().parent().unwrap().join("python-venv");
    let python = venv_python(&venv);
    if !python.is_file() {
        let made = Command::new("python3").args(["-m", "venv"]).arg(&venv).output();
        match made {
            Err(e) => return Err(format!("no python3 on PATH ({e}); install python3 and python3-venv")),
            Ok(o) if !o.status.success() => {
                // A half-made venv (no ensurepip) would be mistaken for a made one next time.
                let _ = std::fs::remove_dir_all(&venv);
                return Err(format!(
                    "`python3 -m venv {}` failed (Debian: apt-get install python3-venv): {}",
                    venv.display(),
                    String::from_utf8_lossy(&o.stderr).trim()
                ));
            }
            Ok(_) => {}
        }
    }
    // Reinstalled every time (quick when the pinned dependencies are there
    // already), so the tests run the package as it is in python/.
    let pkg = repo().join("python");
    let out = Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"])
        .arg(format!("{}[test]", pkg.display()))
        .output()
        .map_err(|e| format!("{}: {e}", python.display()))?;
    if !out.status.success() {
        return Err(format!(
            "pip install {}[test] (iceoryx2==0.10.0, numpy, pytest from PyPI) failed: {}",
            pkg.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(python)
}

#[test]
fn python_client_layouts_state_stream_external_world_and_goals() {
    let python = match prepare() {
        Ok(p) => p,
        Err(why) => return skip(&why),
    };
    // One pytest process; its live tests start one `horizon run` at a time.
    let out = Command::new(&python)
        .args(["-m", "pytest", "-v", "-s", "-p", "no:cacheprovider", "python/tests"])
        .current_dir(repo())
        .env("HORIZON_BIN_DIR", target_dir())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}");
    assert!(out.status.success(), "the Python tests failed ({:?}):\n{stdout}\n{stderr}", out.status);
    for name in [
        "test_every_type_has_a_mirror",
        "test_state_is_seen_whole_at_1khz",
        "test_an_obstacle_published_from_python_is_avoided",
        "test_a_goal_sent_from_python_is_reached",
    ] {
        assert!(stdout.contains(name) && !stdout.contains("SKIPPED"), "{name} did not run:\n{stdout}");
    }
    for tag in ["py-state-", "py-world-", "py-goal-"] {
        assert!(common::processes_with(tag).is_empty(), "processes left: {:?}", common::processes_with(tag));
    }
}
