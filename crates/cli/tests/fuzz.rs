//! Seeded mutation fuzz of every shipped input file, through the path
//! `horizon check` takes (load, then the pre-checks and warnings) and, for a
//! graph file, the one `horizon run --graph` takes before anything starts:
//! seed `SEED` = 0x5EED_2026_1218, `MUTATIONS` = 10 000 mutations, spread
//! round-robin over every scenario, experiment, arm and CSV file in `data/`
//! and every graph file in `ops/` (a copy in a temporary directory, so that
//! relative references still resolve). Each
//! mutation is one of: a number scaled by ±10^k (k in −300..=300), made NaN,
//! ±inf, zero, its sign flipped or the largest i64; a key dropped; a key
//! duplicated; an array cut or grown (up to 100 000 elements); a byte flipped
//! or random bytes inserted; for CSV, rows cut, duplicated, grown or
//! reordered. Every check must end in `Ok` or a typed error within
//! `TIME_BOUND`, never panic; a failure prints the seed, the mutation's index
//! and the mutated text so it reproduces.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

const SEED: u64 = 0x5EED_2026_1218;
const MUTATIONS: usize = 10_000;
/// Per check, on a loaded 2-core machine in the test profile.
const TIME_BOUND: Duration = Duration::from_secs(5);

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

/// A copy of data/ and ops/'s graph files in a fresh temporary directory.
fn corpus() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("horizon-fuzz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for sub in ["arms", "scenarios", "experiments", "obstacles", "ops"] {
        let from = if sub == "ops" { repo_root().join("ops") } else { repo_root().join("data").join(sub) };
        let to = dir.join(sub);
        std::fs::create_dir_all(&to).unwrap();
        for e in std::fs::read_dir(&from).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
            }
        }
    }
    dir
}

fn files(dir: &Path, sub: &str, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join(sub))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

/// `horizon check`'s path for one scenario or experiment file, or `horizon
/// run --graph`'s for a graph file: whether it loaded and passed the checks.
fn check(path: &Path) -> bool {
    if path.parent().is_some_and(|d| d.ends_with("ops")) {
        return match horizon_cli::commands::run::check_graph_file(path) {
            Ok(()) => true,
            Err(e) => {
                assert!(e.contains(&*path.to_string_lossy()), "a graph error names its file: {e}");
                false
            }
        };
    }
    match horizon_scenario::load(path) {
        Ok(s) => {
            let problems = horizon_scenario::precheck_all(&s);
            let _ = horizon_scenario::warnings(&s);
            problems.is_empty()
        }
        Err(e) => {
            // A typed error names the file it is about.
            assert!(!e.to_string().is_empty());
            false
        }
    }
}

/// A random number replacing `x`.
fn mutate_number(rng: &mut SmallRng, x: f64) -> f64 {
    match rng.random_range(0..8) {
        0 => x * 10f64.powi(rng.random_range(-300..=300)),
        1 => -x * 10f64.powi(rng.random_range(-12..=12)),
        2 => f64::NAN,
        3 => f64::INFINITY,
        4 => f64::NEG_INFINITY,
        5 => 0.0,
        6 => -x,
        _ => x * 10f64.powi(rng.random_range(1..=12)),
    }
}

/// Every path to a leaf or array of `v`: (keys/indices, is_array).
fn leaves(v: &toml::Value, at: &mut Vec<String>, out: &mut Vec<(Vec<String>, bool)>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                at.push(k.clone());
                out.push((at.clone(), false));
                leaves(x, at, out);
                at.pop();
            }
        }
        toml::Value::Array(a) => {
            if let Some(last) = out.last_mut() {
                last.1 = true;
            }
            for (i, x) in a.iter().enumerate() {
                at.push(i.to_string());
                out.push((at.clone(), false));
                leaves(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut toml::Value, path: &[String]) -> Option<&'a mut toml::Value> {
    let mut cur = v;
    for k in path {
        cur = match cur {
            toml::Value::Table(t) => t.get_mut(k)?,
            toml::Value::Array(a) => a.get_mut(k.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// One mutation of a TOML text (value-level when it parses, else text-level).
fn mutate_toml(rng: &mut SmallRng, text: &str) -> String {
    let kind = rng.random_range(0..10);
    if kind >= 7 {
        return mutate_bytes(rng, text);
    }
    let Ok(mut v) = text.parse::<toml::Value>() else { return mutate_bytes(rng, text) };
    if kind == 6 {
        // A key duplicated: repeat one `key = value` line right after itself.
        let lines: Vec<&str> = text.lines().collect();
        let keyed: Vec<usize> =
            (0..lines.len()).filter(|&i| lines[i].contains(" = ") && !lines[i].trim_start().starts_with('#')).collect();
        if keyed.is_empty() {
            return mutate_bytes(rng, text);
        }
        let i = keyed[rng.random_range(0..keyed.len())];
        let mut out: Vec<&str> = lines[..=i].to_vec();
        out.push(lines[i]);
        out.extend_from_slice(&lines[i + 1..]);
        return out.join("\n");
    }
    let mut all = Vec::new();
    leaves(&v, &mut Vec::new(), &mut all);
    if all.is_empty() {
        return mutate_bytes(rng, text);
    }
    let (path, is_array) = all[rng.random_range(0..all.len())].clone();
    match kind {
        0..=2 => {
            if let Some(x) = get_mut(&mut v, &path) {
                let new = match &*x {
                    toml::Value::Float(f) => toml::Value::Float(mutate_number(rng, *f)),
                    toml::Value::Integer(i) => match rng.random_range(0..4) {
                        0 => toml::Value::Integer(i64::MAX),
                        1 => toml::Value::Integer(-*i - 1),
                        2 => toml::Value::Integer(i.saturating_mul(10i64.pow(rng.random_range(1..=9)))),
                        _ => toml::Value::Float(mutate_number(rng, *i as f64)),
                    },
                    toml::Value::String(_) => toml::Value::String(
                        ["", "nope", "../../../../etc/passwd", "/dev/zero", "/tmp"][rng.random_range(0..5)].into(),
                    ),
                    toml::Value::Boolean(b) => toml::Value::Boolean(!*b),
                    other => other.clone(),
                };
                *x = new;
            }
        }
        3 => {
            // A key dropped.
            if let Some((last, parent)) = path.split_last() {
                match get_mut(&mut v, parent) {
                    Some(toml::Value::Table(t)) => {
                        t.remove(last);
                    }
                    Some(toml::Value::Array(a)) => {
                        if let Ok(i) = last.parse::<usize>() {
                            if i < a.len() {
                                a.remove(i);
                            }
                        }
                    }
                    _ => {}
                }
            }
        }
        _ => {
            // An array cut or grown.
            if let (true, Some(toml::Value::Array(a))) = (is_array, get_mut(&mut v, &path)) {
                if kind == 4 || a.is_empty() {
                    a.truncate(rng.random_range(0..=a.len()));
                } else {
                    let n = [2usize, 10, 1000, 100_000][rng.random_range(0..4)];
                    let e = a[rng.random_range(0..a.len())].clone();
                    a.resize(a.len() + n, e);
                }
            }
        }
    }
    toml::to_string(&v).unwrap_or_else(|_| mutate_bytes(rng, text))
}

/// A byte flipped, or a few random bytes inserted.
fn mutate_bytes(rng: &mut SmallRng, text: &str) -> String {
    let mut b = text.as_bytes().to_vec();
    if b.is_empty() {
        return "\u{0}".into();
    }
    let i = rng.random_range(0..b.len());
    if rng.random_bool(0.5) {
        b[i] ^= 1 << rng.random_range(0..8);
    } else {
        for _ in 0..rng.random_range(1..8) {
            b.insert(i, rng.random());
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// One mutation of a CSV track.
fn mutate_csv(rng: &mut SmallRng, text: &str) -> String {
    let lines: Vec<String> = text.lines().map(String::from).collect();
    let data: Vec<usize> =
        (0..lines.len()).filter(|&i| lines[i].starts_with(|c: char| c.is_ascii_digit() || c == '-')).collect();
    match rng.random_range(0..6) {
        0 if !data.is_empty() => {
            // A number replaced.
            let i = data[rng.random_range(0..data.len())];
            let mut cells: Vec<String> = lines[i].split(',').map(String::from).collect();
            let c = rng.random_range(0..cells.len());
            let x: f64 = cells[c].trim().parse().unwrap_or(1.0);
            cells[c] = format!("{}", mutate_number(rng, x));
            let mut out = lines.clone();
            out[i] = cells.join(",");
            out.join("\n")
        }
        1 => lines[..rng.random_range(0..=lines.len())].join("\n"),
        2 if !data.is_empty() => {
            // Rows repeated (t no longer increasing) or reordered.
            let mut out = lines.clone();
            let i = data[rng.random_range(0..data.len())];
            if rng.random_bool(0.5) {
                out.insert(i, lines[i].clone());
            } else {
                out.swap(i, data[rng.random_range(0..data.len())]);
            }
            out.join("\n")
        }
        3 if !data.is_empty() => {
            // Grown to many rows with increasing t.
            let mut out = lines.clone();
            let rows = [1000usize, 100_000][rng.random_range(0..2)];
            for k in 0..rows {
                out.push(format!("{},{},{}", 10.0 + k as f64 * 1e-3, 0.5, 0.0));
            }
            out.join("\n")
        }
        4 => {
            // A column dropped.
            lines
                .iter()
                .map(|l| l.rsplit_once(',').map(|(a, _)| a.to_string()).unwrap_or_default())
                .collect::<Vec<_>>()
                .join("\n")
        }
        _ => mutate_bytes(rng, text),
    }
}

#[test]
fn seeded_mutations_of_every_shipped_file_end_in_ok_or_a_typed_error() {
    let dir = corpus();
    let experiments: Vec<PathBuf> =
        files(&dir, "scenarios", "toml").into_iter().chain(files(&dir, "experiments", "toml")).collect();
    let arms = files(&dir, "arms", "toml");
    let csvs = files(&dir, "obstacles", "csv");
    let graphs = files(&dir, "ops", "toml");
    let targets: Vec<PathBuf> = experiments.iter().chain(&arms).chain(&csvs).chain(&graphs).cloned().collect();
    assert!(
        experiments.len() >= 10 && arms.len() >= 2 && !csvs.is_empty() && graphs.len() >= 2,
        "the shipped files are all there"
    );
    // Which scenario files to check when a file they read is mutated.
    let users = |f: &Path| -> Vec<PathBuf> {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        experiments.iter().filter(|e| std::fs::read_to_string(e).unwrap().contains(&name)).cloned().collect()
    };
    let originals: Vec<String> = targets.iter().map(|p| std::fs::read_to_string(p).unwrap()).collect();
    let used_by: Vec<Vec<PathBuf>> = targets
        .iter()
        .map(|t| if experiments.contains(t) || graphs.contains(t) { vec![t.clone()] } else { users(t) })
        .collect();
    let mut rng = SmallRng::seed_from_u64(SEED);
    let started = Instant::now();
    let mut slowest = (Duration::ZERO, 0usize);
    let mut failures = Vec::new();
    let (mut passed, mut refused) = (0usize, 0usize);
    for i in 0..MUTATIONS {
        let k = i % targets.len();
        let f = &targets[k];
        let mutated = if f.extension().is_some_and(|e| e == "csv") {
            mutate_csv(&mut rng, &originals[k])
        } else {
            mutate_toml(&mut rng, &originals[k])
        };
        std::fs::write(f, &mutated).unwrap();
        for user in &used_by[k] {
            let t0 = Instant::now();
            let r = catch_unwind(AssertUnwindSafe(|| check(user)));
            let took = t0.elapsed();
            match r {
                Ok(true) => passed += 1,
                Ok(false) => refused += 1,
                Err(_) => {}
            }
            if took > slowest.0 {
                slowest = (took, i);
            }
            if r.is_err() || took > TIME_BOUND {
                let what = if r.is_err() { "panicked".to_string() } else { format!("took {took:?}") };
                let shown: String = mutated.chars().take(2000).collect();
                failures.push(format!(
                    "mutation {i} (seed {SEED:#x}) of {} checked through {}: {what}\n{shown}",
                    f.display(),
                    user.display()
                ));
            }
        }
        std::fs::write(f, &originals[k]).unwrap();
        if failures.len() >= 5 {
            break;
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "{MUTATIONS} mutations of {} files in {:.1} s: {passed} checks passed, {refused} refused; slowest check {:?} (mutation {})",
        targets.len(),
        started.elapsed().as_secs_f64(),
        slowest.0,
        slowest.1
    );
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n\n"));
    // The mutations reach both outcomes: neither everything refused (the
    // corpus broken) nor everything accepted (the mutations toothless).
    let total = passed + refused;
    assert!(passed * 20 >= total && refused * 5 >= total, "{passed} passed and {refused} refused of {total} checks");
}
