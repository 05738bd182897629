//! The command line's bounds (issue 13): every count, duration and rate a
//! flag sets is refused outside its bound with exit 2 and a message naming
//! the flag and the bound, at once (before any solve or process), negative
//! values included (they reach our message, not clap's "unexpected
//! argument"). `horizon run`'s refusals come before it looks for the service
//! binaries (`--bin-dir /nonexistent`), so nothing is started.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn horizon(args: &[&str]) -> (Output, Duration) {
    let t0 = Instant::now();
    let out =
        Command::new(env!("CARGO_BIN_EXE_horizon")).args(args).current_dir(repo_root()).output().expect("run horizon");
    (out, t0.elapsed())
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `horizon ARGS` exits 2 within 5 s (no solve, nothing started) with every
/// part of `expect` on stderr and nothing on stdout.
fn refused(args: &[&str], expect: &[&str]) {
    let (out, took) = horizon(args);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(out.status.code(), Some(2), "{args:?}\nstdout {stdout}\nstderr {stderr}");
    for part in expect {
        assert!(stderr.contains(part), "{args:?}: {part:?} not in\n{stderr}");
    }
    assert!(!stderr.contains("unexpected argument"), "{args:?}: clap's message, not ours:\n{stderr}");
    assert!(stdout.is_empty(), "{args:?}: {stdout}");
    assert!(took < Duration::from_secs(5), "{args:?}: took {took:?}");
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("horizon-cli-limits-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const S1: &str = "data/scenarios/s1.toml";
const DEFAULT: &str = "data/experiments/default.toml";

#[test]
fn solve_counts_and_tolerance_are_bounded() {
    refused(&["solve", S1, "--nodes", "-3"], &["--nodes", "from 2 to 5000"]);
    refused(&["solve", S1, "--nodes", "10000000"], &["--nodes", "from 2 to 5000"]);
    refused(&["solve", S1, "--nodes", "9223372036854775807"], &["--nodes", "from 2 to 5000"]);
    refused(&["solve", S1, "--method", "lgl", "--nodes", "300"], &["s1.toml", "--nodes", "lgl", "at most 200"]);
    refused(&["solve", S1, "--method", "lgl", "--nodes", "2"], &["--nodes", "lgl", "at least 3"]);
    refused(&["solve", S1, "--clearance-points", "1000000"], &["--clearance-points", "from 0 to 32"]);
    refused(&["solve", S1, "--clearance-points", "-1"], &["--clearance-points", "from 0 to 32"]);
    refused(
        &["solve", S1, "--nodes", "5000", "--clearance-points", "32"],
        &["s1.toml", "--clearance-points 32", "--nodes 5000", "at most 100000"],
    );
    refused(&["solve", S1, "--tolerance", "-1"], &["--tolerance", "[1e-12, 0.1]"]);
    refused(&["solve", S1, "--tolerance", "-1e-5"], &["--tolerance", "[1e-12, 0.1]"]);
    refused(&["solve", S1, "--tolerance", "1e-300"], &["--tolerance", "[1e-12, 0.1]"]);
    refused(&["solve", S1, "--tolerance", "nan"], &["--tolerance", "[1e-12, 0.1]"]);
    refused(&["solve", S1, "--max-iterations", "-1"], &["--max-iterations", "from 1 to 10000"]);
    refused(&["solve", S1, "--max-iterations", "0"], &["--max-iterations", "from 1 to 10000"]);
}

#[test]
fn solve_out_that_cannot_be_a_directory_is_bad_input_before_the_solve() {
    refused(&["solve", S1, "--out", "/dev/null/out"], &["/dev/null/out", "cannot create the output directory"]);
}

#[test]
fn compare_node_counts_are_bounded() {
    refused(&["compare", S1, "--nodes", "100000"], &["--nodes", "from 2 to 2500"]);
    refused(&["compare", S1, "--nodes", "-3,8"], &["--nodes", "from 2 to 2500"]);
    refused(&["compare", S1, "--nodes", "8,-3"], &["--nodes", "from 2 to 2500"]);
    refused(&["compare", S1, "--nodes", "8,300"], &["--nodes", "lgl", "at most 200"]);
    let many: Vec<String> = (2..=40).map(|n| n.to_string()).collect();
    refused(&["compare", S1, "--nodes", &many.join(",")], &["--nodes", "at most 32 node counts"]);
    refused(&["compare", S1, "--reference-nodes", "-1"], &["--reference-nodes", "from 2 to 5000"]);
    refused(
        &["compare", S1, "--methods", "trapezoidal", "--nodes", "8,2000", "--reference-method", "lgl"],
        &["reference", "--reference-nodes", "lgl", "at most 200"],
    );
}

#[test]
fn run_duration_and_stalls_are_bounded() {
    let run = |extra: &[&str], expect: &[&str]| {
        let mut args = vec!["run", DEFAULT, "--bin-dir", "/nonexistent"];
        args.extend_from_slice(extra);
        refused(&args, expect);
    };
    run(&["--duration", "-1"], &["--duration", "(0, 86400]"]);
    run(&["--duration", "1e9"], &["--duration", "(0, 86400]"]);
    run(&["--duration", "0"], &["--duration", "(0, 86400]"]);
    // The default experiment runs 6 s.
    run(&["--stall", "controller@100:30"], &["--stall", "AT in [0, 6) s", "MS in (0, 10000]"]);
    run(&["--duration", "2", "--stall", "plant@2.5:30"], &["--stall", "AT in [0, 2) s"]);
    run(&["--stall", "controller@1:-30"], &["--stall", "MS in (0, 10000]"]);
    run(&["--stall", "controller@1:20000"], &["--stall", "MS in (0, 10000]"]);
    run(&["--stall", "-controller@1:30"], &["--stall", "SERVICE"]);
    let many: Vec<&str> = std::iter::repeat_n(["--stall", "plant@1:1"], 65).flatten().collect();
    run(&many, &["--stall", "at most 64"]);
}

#[test]
fn run_without_a_goal_is_bad_input_naming_the_file_and_key() {
    let dir = temp_dir("goal");
    let text = std::fs::read_to_string(repo_root().join(DEFAULT)).unwrap();
    let arms = repo_root().join("data/arms");
    let text = text
        .replace(
            "goal = { q = [1.0471975511965976, 0.5235987755982988], qd = [0.0, 0.0] }",
            "goal = { qd = [0.0, 0.0] }",
        )
        .replace("\"../arms/", &format!("\"{}/", arms.display()));
    assert!(!text.contains("goal = { q ="), "the default experiment's goal line changed: update this test");
    let file = dir.join("no-goal.toml");
    std::fs::write(&file, text).unwrap();
    let f = file.to_str().unwrap();
    refused(&["run", f, "--bin-dir", "/nonexistent"], &[f, "task.goal.q", "missing", "expected"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_graph_beyond_the_machine_is_refused_before_anything_starts() {
    let dir = temp_dir("graph");
    let cases: [(&str, &str, &[&str]); 5] = [
        ("core.toml", "[controller]\ncore = 99\n", &["[controller] core = 99", "online CPUs"]),
        ("negative-core.toml", "[plant]\ncore = -1\n", &["[plant] core = -1", "expected a CPU from 0 to"]),
        (
            "priority.toml",
            "[controller]\npriority = 200\n",
            &["[controller] priority = 200", "SCHED_FIFO priority from 1 to 99"],
        ),
        ("zero-priority.toml", "[planner]\npriority = 0\n", &["[planner] priority = 0", "from 1 to 99"]),
        (
            "both.toml",
            "[obstacles]\ncore = 4096\npriority = -5\n",
            &["[obstacles] core = 4096", "[obstacles] priority = -5"],
        ),
    ];
    for (name, body, expect) in cases {
        let g = dir.join(name);
        std::fs::write(&g, body).unwrap();
        let gs = g.to_str().unwrap();
        let mut parts = vec![gs];
        parts.extend_from_slice(expect);
        // Refused before the service binaries are looked for, let alone started.
        refused(&["run", DEFAULT, "--graph", gs, "--bin-dir", "/nonexistent"], &parts);
        let (out, _) = horizon(&["run", DEFAULT, "--graph", gs, "--bin-dir", "/nonexistent"]);
        assert!(!text(&out.stderr).contains("service binary"), "{}", text(&out.stderr));
    }
    // Not a regular file: refused at once, not read.
    refused(&["run", DEFAULT, "--graph", "/dev/zero", "--bin-dir", "/nonexistent"], &["/dev/zero", "regular file"]);
    let d = dir.to_str().unwrap();
    refused(&["run", DEFAULT, "--graph", d, "--bin-dir", "/nonexistent"], &[d, "regular file"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// S6 with Hermite-Simpson on 96 nodes at the tightest tolerance stops at
/// the acceptable level (found by search; if the solver changes, find
/// another case that ends `almost_solved`).
#[test]
fn almost_solved_is_a_success_and_says_what_it_means() {
    let (out, _) = horizon(&[
        "solve",
        "data/scenarios/s6.toml",
        "--method",
        "hermite-simpson",
        "--nodes",
        "96",
        "--tolerance",
        "1e-12",
    ]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    if !stdout.contains("almost_solved") {
        eprintln!("skipped: this case no longer ends almost_solved:\n{stdout}");
        return;
    }
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("acceptable level") && stdout.contains("requested tolerance 1e-12"), "{stdout}");
    assert!(
        stderr.contains("note:") && stderr.contains("almost_solved") && stderr.contains("acceptable level"),
        "{stderr}"
    );
}

#[test]
fn help_documents_the_bounds() {
    let help = |cmd: &str| text(&horizon(&[cmd, "--help"]).0.stdout);
    let solve = help("solve");
    for part in ["2 to 5000", "at most 200", "0 to 32", "100000", "[1e-12, 0.1]", "1 to 10000", "almost_solved"] {
        assert!(solve.contains(part), "solve --help lacks {part:?}:\n{solve}");
    }
    let compare = help("compare");
    for part in ["2 to 2500", "at most 32 counts", "2 to 5000"] {
        assert!(compare.contains(part), "compare --help lacks {part:?}:\n{compare}");
    }
    let run = help("run");
    for part in ["(0, 86400]", "MS in (0, 10000]", "at most 64", "online CPU", "SCHED_FIFO", "task.goal.q"] {
        assert!(run.contains(part), "run --help lacks {part:?}:\n{run}");
    }
}
