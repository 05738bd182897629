//! `horizon deploy systemd`: the units generated from the shipped graph
//! carry the placement, supervision, epoch and watchdog keys they promise;
//! `systemd-analyze verify` accepts them where it is installed (a loud SKIP
//! on stderr where it is not); bad input is refused with exit 2 and a
//! message naming what was wrong. Nothing is started.
//!
//! The service binaries are stand-ins (empty executable scripts in a temporary
//! `--bin-dir`): `verify` needs every `ExecStart=` program to exist, and the
//! test must not depend on which profile happens to be built.

use std::collections::BTreeMap;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SERVICES: [&str; 4] = ["plant", "obstacles", "planner", "controller"];

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

/// A fresh temporary folder for one test.
fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("horizon-deploy-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A bin dir with an executable stand-in for each service.
fn stub_bins(dir: &Path) -> PathBuf {
    let bins = dir.join("bin");
    std::fs::create_dir_all(&bins).unwrap();
    for s in SERVICES {
        let p = bins.join(format!("horizon-{s}"));
        std::fs::write(&p, "#!/bin/sh\nexit 0\n").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    bins.canonicalize().unwrap()
}

fn deploy(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_horizon"))
        .arg("deploy")
        .args(args)
        .current_dir(repo_root())
        .output()
        .expect("run horizon")
}

/// A unit file as section → key → values (a key may repeat).
type Unit = BTreeMap<String, BTreeMap<String, Vec<String>>>;

fn parse_unit(path: &Path) -> Unit {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut unit = Unit::new();
    let mut section = String::new();
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')) {
        if let Some(s) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            section = s.to_string();
            continue;
        }
        let (k, v) = line.split_once('=').unwrap_or_else(|| panic!("{}: not KEY=VALUE: {line}", path.display()));
        unit.entry(section.clone()).or_default().entry(k.to_string()).or_default().push(v.to_string());
    }
    unit
}

/// The one value of `section.key`, or `None` when absent.
fn get<'a>(u: &'a Unit, section: &str, key: &str) -> Option<&'a str> {
    let v = u.get(section)?.get(key)?;
    assert_eq!(v.len(), 1, "[{section}] {key} given {} times", v.len());
    Some(v[0].as_str())
}

fn words(u: &Unit, section: &str, key: &str) -> Vec<String> {
    get(u, section, key).unwrap_or("").split_whitespace().map(String::from).collect()
}

/// `systemd-analyze verify` on the units, where it is installed: exit 0 and
/// no complaint about our units (it exits 0 on an unknown key, so its
/// warnings count as failures here).
fn verify(dir: &Path, set: &str) {
    let Some(analyze) =
        ["/usr/bin/systemd-analyze", "/bin/systemd-analyze"].into_iter().find(|p| Path::new(p).is_file())
    else {
        eprintln!("SKIP: systemd-analyze is not installed: the units were NOT verified by systemd (only their keys were checked)");
        return;
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(&format!("horizon-{set}")))
        .collect();
    files.sort();
    let out = Command::new(analyze).arg("verify").args(&files).output().expect("run systemd-analyze");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let ours: Vec<&str> = stderr.lines().filter(|l| l.contains(&format!("horizon-{set}"))).collect();
    assert!(out.status.success() && ours.is_empty(), "systemd-analyze verify refused the units:\n{stderr}");
}

#[test]
fn units_from_the_shipped_graph_carry_their_keys_and_verify() {
    let dir = scratch("shipped");
    let bins = stub_bins(&dir);
    let out_dir = dir.join("units");
    let set = "deploytest";
    let out = deploy(&[
        "systemd",
        "--graph",
        "ops/graph.toml",
        "--set",
        set,
        "--bin-dir",
        bins.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        stdout.contains("systemctl daemon-reload") && stdout.contains(&format!("systemctl start horizon-{set}.target"))
    );

    // Exactly the set's units, no temporary file left behind.
    let mut names: Vec<String> =
        std::fs::read_dir(&out_dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    let mut want: Vec<String> = SERVICES.iter().map(|s| format!("horizon-{set}-{s}.service")).collect();
    want.push(format!("horizon-{set}-epoch.service"));
    want.push(format!("horizon-{set}.target"));
    want.sort();
    assert_eq!(names, want);
    for n in &names {
        assert!(stdout.contains(n.as_str()), "the written units are listed: {n}\n{stdout}");
    }

    let unit = |what: &str| parse_unit(&out_dir.join(format!("horizon-{set}-{what}.service")));
    let target = parse_unit(&out_dir.join(format!("horizon-{set}.target")));
    let epoch_file = format!("/run/horizon-{set}/epoch");
    let experiment = repo_root().join("data/experiments/default.toml").display().to_string();

    for s in SERVICES {
        let u = unit(s);
        let exec = words(&u, "Service", "ExecStart");
        assert_eq!(exec[0], bins.join(format!("horizon-{s}")).display().to_string(), "{s}: absolute program");
        let pair = |flag: &str| exec.iter().position(|w| w == flag).map(|i| exec[i + 1].clone());
        assert_eq!(pair("--experiment").as_deref(), Some(experiment.as_str()), "{s}: absolute experiment");
        assert_eq!(pair("--run-id").as_deref(), Some(set), "{s}");
        assert_eq!(pair("--epoch-file").as_deref(), Some(epoch_file.as_str()), "{s}: the shared epoch");
        assert_eq!(pair("--duration").as_deref(), Some("0"), "{s}: runs until SIGTERM");
        assert!(!exec.iter().any(|w| w == "--epoch-ns"), "{s}: no fixed epoch in a unit");
        assert_eq!(get(&u, "Unit", "PartOf"), Some(format!("horizon-{set}.target").as_str()), "{s}");
        assert_eq!(get(&u, "Unit", "Requires"), Some(format!("horizon-{set}-epoch.service").as_str()), "{s}");
        assert_eq!(get(&u, "Install", "WantedBy"), Some(format!("horizon-{set}.target").as_str()), "{s}");
        // Supervision budget: 5 restarts within 60 s → 6 starts.
        assert_eq!(get(&u, "Unit", "StartLimitBurst"), Some("6"), "{s}");
        assert_eq!(get(&u, "Unit", "StartLimitIntervalSec"), Some("60000ms"), "{s}");
        assert_eq!(get(&u, "Service", "RestartSec"), Some("20ms"), "{s}");
    }
    // Start order: epoch, plant, obstacles, planner, controller.
    assert_eq!(words(&unit("plant"), "Unit", "After"), [format!("horizon-{set}-epoch.service")]);
    for (s, prev) in [("obstacles", "plant"), ("planner", "obstacles"), ("controller", "planner")] {
        assert!(
            words(&unit(s), "Unit", "After").contains(&format!("horizon-{set}-{prev}.service")),
            "{s} after {prev}"
        );
    }

    let ctl = unit("controller");
    assert_eq!(get(&ctl, "Service", "Type"), Some("notify"));
    assert_eq!(get(&ctl, "Service", "NotifyAccess"), Some("main"));
    assert_eq!(get(&ctl, "Service", "WatchdogSec"), Some("2000ms"));
    assert_eq!(get(&ctl, "Service", "CPUAffinity"), Some("1"));
    assert_eq!(get(&ctl, "Service", "CPUSchedulingPolicy"), Some("fifo"));
    assert_eq!(get(&ctl, "Service", "CPUSchedulingPriority"), Some("80"));
    assert_eq!(get(&ctl, "Service", "LimitRTPRIO"), Some("80"));
    assert_eq!(get(&ctl, "Service", "LimitMEMLOCK"), Some("infinity"));
    assert_eq!(get(&ctl, "Service", "Restart"), Some("no"));
    assert!(words(&ctl, "Service", "ExecStart").windows(2).any(|w| w == ["--floor-ticks", "1000"]), "graph args");

    let plant = unit("plant");
    assert_eq!(get(&plant, "Service", "Type"), Some("simple"));
    assert_eq!(get(&plant, "Service", "CPUAffinity"), Some("0"));
    assert_eq!(get(&plant, "Service", "CPUSchedulingPriority"), Some("70"));
    assert_eq!(get(&plant, "Service", "LimitMEMLOCK"), Some("infinity"));
    assert_eq!(get(&plant, "Service", "Restart"), Some("no"));

    let planner = unit("planner");
    assert_eq!(get(&planner, "Service", "Restart"), Some("on-failure"));
    assert_eq!(get(&planner, "Service", "CPUAffinity"), Some("0"));
    assert_eq!(get(&planner, "Service", "CPUSchedulingPolicy"), None, "best effort: no SCHED_FIFO");
    assert_eq!(get(&planner, "Service", "LimitMEMLOCK"), None);
    assert_eq!(get(&unit("obstacles"), "Service", "Restart"), Some("on-failure"));

    // The target: starts everything, stops with a critical service.
    let wants = words(&target, "Unit", "Wants");
    for s in SERVICES.iter().map(|s| s.to_string()).chain(["epoch".to_string()]) {
        assert!(wants.contains(&format!("horizon-{set}-{s}.service")), "target wants {s}: {wants:?}");
    }
    let mut binds = words(&target, "Unit", "BindsTo");
    binds.sort();
    assert_eq!(binds, [format!("horizon-{set}-controller.service"), format!("horizon-{set}-plant.service")]);
    assert_eq!(get(&target, "Install", "WantedBy"), Some("multi-user.target"));

    // The epoch unit writes the file every service reads.
    let ep = unit("epoch");
    assert_eq!(get(&ep, "Service", "Type"), Some("oneshot"));
    assert_eq!(get(&ep, "Service", "RemainAfterExit"), Some("yes"));
    assert_eq!(get(&ep, "Service", "RuntimeDirectory"), Some(format!("horizon-{set}").as_str()));
    let exec = words(&ep, "Service", "ExecStart");
    assert!(Path::new(&exec[0]).is_absolute() && exec[1..] == ["deploy", "epoch", epoch_file.as_str()], "{exec:?}");
    assert_eq!(get(&ep, "Unit", "PartOf"), Some(format!("horizon-{set}.target").as_str()));

    verify(&out_dir, set);

    // Generating again over the same folder replaces the units.
    let again =
        deploy(&["systemd", "--set", set, "--bin-dir", bins.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_eq!(again.status.code(), Some(0), "{}", String::from_utf8_lossy(&again.stderr));
    assert_eq!(std::fs::read_dir(&out_dir).unwrap().count(), 6);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn supervision_keys_of_the_graph_reach_the_units() {
    let dir = scratch("policy");
    let bins = stub_bins(&dir);
    let graph = dir.join("graph.toml");
    std::fs::write(
        &graph,
        "[planner]\nrestart = \"always\"\nrestart_backoff_ms = 150\nmax_restarts = 3\nrestart_window_s = 10\n\
         [controller]\ncritical = false\nrestart = \"on-failure\"\n[obstacles]\nrestart = \"never\"\n",
    )
    .unwrap();
    let out_dir = dir.join("units");
    let out = deploy(&[
        "systemd",
        "--graph",
        graph.to_str().unwrap(),
        "--set",
        "pol",
        "--bin-dir",
        bins.to_str().unwrap(),
        "--watchdog-ms",
        "500",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let unit = |what: &str| parse_unit(&out_dir.join(format!("horizon-pol-{what}.service")));
    let planner = unit("planner");
    assert_eq!(get(&planner, "Service", "Restart"), Some("always"));
    assert_eq!(get(&planner, "Service", "RestartSec"), Some("150ms"));
    assert_eq!(get(&planner, "Unit", "StartLimitBurst"), Some("4"));
    assert_eq!(get(&planner, "Unit", "StartLimitIntervalSec"), Some("10000ms"));
    assert_eq!(get(&unit("obstacles"), "Service", "Restart"), Some("no"));
    let ctl = unit("controller");
    assert_eq!(get(&ctl, "Service", "Restart"), Some("on-failure"));
    assert_eq!(get(&ctl, "Service", "WatchdogSec"), Some("500ms"));
    // No placement in this graph: no affinity, no real-time keys.
    assert_eq!(get(&ctl, "Service", "CPUAffinity"), None);
    assert_eq!(get(&ctl, "Service", "CPUSchedulingPolicy"), None);
    let target = parse_unit(&out_dir.join("horizon-pol.target"));
    assert_eq!(words(&target, "Unit", "BindsTo"), ["horizon-pol-plant.service"], "only the plant stays critical");
    verify(&out_dir, "pol");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_refused_with_exit_2_naming_it() {
    let dir = scratch("bad");
    let bins = stub_bins(&dir);
    let b = bins.to_str().unwrap();
    let units = dir.join("units");
    let u = units.to_str().unwrap();
    let check = |args: &[&str], needles: &[&str]| {
        let out = deploy(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        for n in needles {
            assert!(stderr.contains(n), "{args:?}: expected {n:?} in: {stderr}");
        }
    };
    // An unknown graph key: the file and the key.
    let graph = dir.join("typo.toml");
    std::fs::write(&graph, "[controller]\ncore = 1\npriorty = 80\n").unwrap();
    check(&["systemd", "--graph", graph.to_str().unwrap(), "--bin-dir", b, "--out", u], &["typo.toml", "priorty"]);
    // A bad --set.
    check(&["systemd", "--set", "two words", "--bin-dir", b, "--out", u], &["--set", "[A-Za-z0-9_.-]"]);
    check(&["systemd", "--set", "", "--bin-dir", b, "--out", u], &["--set"]);
    // An --out that is a file.
    let file = dir.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    check(&["systemd", "--bin-dir", b, "--out", file.to_str().unwrap()], &["--out", "not a directory"]);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory", "the file is left alone");
    // No service binaries.
    check(&["systemd", "--bin-dir", dir.to_str().unwrap(), "--out", u], &["horizon-plant", "--bin-dir"]);
    // A missing experiment, a bad watchdog.
    check(
        &["systemd", "--experiment", "data/experiments/nope.toml", "--bin-dir", b, "--out", u],
        &["--experiment", "nope.toml"],
    );
    check(&["systemd", "--watchdog-ms", "5", "--bin-dir", b, "--out", u], &["--watchdog-ms", "100"]);
    assert!(!units.exists(), "nothing is written on bad input");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_epoch_unit_command_writes_a_monotonic_time() {
    let dir = scratch("epoch");
    let f = dir.join("epoch");
    let read = || -> u64 { std::fs::read_to_string(&f).unwrap().trim().parse().expect("one decimal number") };
    let out = deploy(&["epoch", f.to_str().unwrap(), "--ahead-ms", "0"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let first = read();
    assert!(first > 0);
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), first.to_string());
    // Rewritten at each start of the set: later, and the ahead time added.
    let out = deploy(&["epoch", f.to_str().unwrap(), "--ahead-ms", "60000"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(read() >= first + 60_000_000_000);
    // A folder that does not exist: a failure naming the file.
    let missing = dir.join("no/such/dir/epoch");
    let out = deploy(&["epoch", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/dir/epoch"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_external_world_has_no_obstacle_unit() {
    let dir = scratch("external");
    let bins = stub_bins(&dir);
    let graph = dir.join("graph.toml");
    std::fs::write(&graph, "[obstacles]\nexternal = true\n").unwrap();
    let out_dir = dir.join("units");
    let out = deploy(&[
        "systemd",
        "--graph",
        graph.to_str().unwrap(),
        "--set",
        "ext",
        "--bin-dir",
        bins.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!out_dir.join("horizon-ext-obstacles.service").exists(), "no obstacle source with an external world");
    let plant = std::fs::read_to_string(out_dir.join("horizon-ext-plant.service")).unwrap();
    assert!(plant.contains("--external-obstacles"), "{plant}");
    let target = parse_unit(&out_dir.join("horizon-ext.target"));
    assert!(!words(&target, "Unit", "Wants").iter().any(|u| u.contains("obstacles")), "{target:?}");
    verify(&out_dir, "ext");
    let _ = std::fs::remove_dir_all(&dir);
}
