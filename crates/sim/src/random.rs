//! Seeded random experiments: plausible arms of 2–6 links, horizontal or
//! vertical, a point-to-point task and one obstacle in the way.
//!
//! The discrete design (links, gravity, obstacle kind) is a function of the
//! seed alone, cycling through all 20 combinations every 20 seeds, so any
//! run of consecutive seeds covers them evenly; the continuous parameters
//! come from a `SmallRng` on (seed, sub-seed). A draw that the loader or
//! [`horizon_scenario::precheck()`] refuses, or whose start or goal pose is
//! too close to the obstacle, is redrawn with the next sub-seed.
//!
//! Every experiment is written as TOML text and loaded by the real loader
//! (`horizon_scenario::load_str`, the parser behind `load`), so it is
//! validated like a shipped file and can be printed ([`experiment_toml`])
//! and run with `horizon run`.

use std::fmt::Write as _;

use horizon_arm::{Obstacle, Point};
use horizon_scenario::Scenario;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Where the obstacle is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObstacleKind {
    /// At rest on the arm's straight joint-space path between start and goal.
    Static,
    /// Moving through that path's region during the task.
    Crossing,
}

impl ObstacleKind {
    /// The kind in words, as the suite's tables and JSON print it.
    pub fn name(self) -> &'static str {
        match self {
            ObstacleKind::Static => "static",
            ObstacleKind::Crossing => "crossing",
        }
    }
}

/// The discrete choices of an experiment, fixed by its seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Design {
    /// Links of the arm, 2–6.
    pub links: usize,
    /// A vertical arm (g = 9.81 m/s²) rather than a horizontal one (g = 0).
    pub gravity: bool,
    /// Whether the obstacle rests or crosses the arm's path.
    pub obstacle: ObstacleKind,
}

/// Seeds after which [`design`] repeats: 5 link counts × gravity off/on ×
/// static/crossing.
pub const DESIGN_CYCLE: u64 = 20;

/// The design of `seed`: links 2–6 cycle fastest, then gravity off/on, then
/// static/crossing.
pub fn design(seed: u64) -> Design {
    Design {
        links: 2 + (seed % 5) as usize,
        gravity: (seed / 5) % 2 == 1,
        obstacle: match (seed / 10) % 2 {
            0 => ObstacleKind::Static,
            _ => ObstacleKind::Crossing,
        },
    }
}

const G: f64 = 9.81;
/// Extra distance (m) beyond the obstacle's radius that the start and goal
/// poses keep from it: more than the planner's 2 cm margin, so that neither
/// end of the task starts or ends inside the planner's inflated ellipses.
const END_MARGIN: f64 = 0.05;
/// Sub-seeds tried before giving up: far more than ever needed (a generator
/// whose draws all fail is a bug in its ranges, not bad luck).
const MAX_DRAWS: u64 = 10_000;

/// The experiment of `seed` (deterministic).
pub fn experiment(seed: u64) -> Scenario {
    match draw_valid(seed) {
        Ok((_, s)) => s,
        Err(why) => panic!("random experiment {seed}: no valid draw in {MAX_DRAWS} sub-seeds (last: {why})"),
    }
}

/// The TOML text of the experiment of `seed` (what [`experiment`] loads).
pub fn experiment_toml(seed: u64) -> String {
    match draw_valid(seed) {
        Ok((text, _)) => text,
        Err(why) => panic!("random experiment {seed}: no valid draw in {MAX_DRAWS} sub-seeds (last: {why})"),
    }
}

fn draw_valid(seed: u64) -> Result<(String, Scenario), String> {
    let mut last = String::new();
    for sub in 0..MAX_DRAWS {
        match draw(seed, sub).and_then(|text| check(&text, seed, sub).map(|s| (text, s))) {
            Ok(done) => return Ok(done),
            Err(why) => last = why,
        }
    }
    Err(last)
}

/// Loads and checks one draw.
fn check(text: &str, seed: u64, sub: u64) -> Result<Scenario, String> {
    // Not written anywhere: the name is for messages (the arm is inline).
    let file = format!("random-{seed}-{sub}.toml");
    let s = horizon_scenario::load_str(text, &file).map_err(|e| e.to_string())?;
    horizon_scenario::precheck(&s).map_err(|p| format!("{p:?}"))?;
    let o = s.obstacles.first().ok_or("no obstacle")?;
    let inflated = |t: f64| Obstacle { at: o.position(t), radius: o.radius + END_MARGIN };
    let goal = s.task.goal.q.ok_or("no goal")?;
    if !s.arm.clearance(&s.task.start.q, &[inflated(0.0)]).is_clear() {
        return Err("start pose too close to the obstacle".into());
    }
    // The obstacle is at rest from the task's end on (path held after its last point).
    if !s.arm.clearance(&goal, &[inflated(s.task.duration)]).is_clear() {
        return Err("goal pose too close to the obstacle".into());
    }
    Ok(s)
}

/// One draw as TOML text.
fn draw(seed: u64, sub: u64) -> Result<String, String> {
    let d = design(seed);
    let n = d.links;
    let mut rng = SmallRng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ sub);

    // Links: lengths sharing a total reach of 0.6–1.2 m, uniform rods.
    let reach = rng.random_range(0.6..1.2);
    let shares: Vec<f64> = (0..n).map(|_| rng.random_range(0.7..1.3)).collect();
    let total: f64 = shares.iter().sum();
    let length: Vec<f64> = shares.iter().map(|w| reach * w / total).collect();
    let mass: Vec<f64> = (0..n).map(|_| rng.random_range(0.5..3.0)).collect();
    // Joint limits ±π at the base (just wider, so that ±π poses are
    // allowed, as in the shipped arms), ±2.8 at the other joints (no link
    // folds back onto the previous one).
    #[allow(clippy::approx_constant)]
    let q_lim: Vec<f64> = (0..n).map(|i| if i == 0 { 3.1416 } else { 2.8 }).collect();
    // Torque limits: 2–3 × the worst static gravity torque at the joint
    // (the arm stretched horizontally), floor 3 N m. Computed with g = 9.81
    // for horizontal arms too: the hardware does not depend on how the arm
    // is mounted, so gravity on and off differ in gravity alone.
    let tau_lim: Vec<f64> = (0..n)
        .map(|i| {
            let mut arm_to = 0.0;
            let mut worst = 0.0;
            for j in i..n {
                worst += G * mass[j] * (arm_to + 0.5 * length[j]);
                arm_to += length[j];
            }
            (rng.random_range(2.0..3.0) * worst).max(3.0)
        })
        .collect();

    // Start and goal at rest: 0.3–1 rad apart per joint, well inside the limits.
    let start: Vec<f64> = q_lim.iter().map(|l| rng.random_range(-0.75..0.75) * l).collect();
    let goal: Vec<f64> = (0..n)
        .map(|i| {
            let step = rng.random_range(0.3..1.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            (start[i] + step).clamp(-0.85 * q_lim[i], 0.85 * q_lim[i])
        })
        .collect();
    let duration = (rng.random_range(2.0..4.0_f64) * 10.0).round() / 10.0;

    // The obstacle, near the tip's straight joint-space path: `depth` inside
    // the radius of the tip at fraction `s` of the way (where the last link
    // passes when moving straight, so that straight motion would hit it),
    // never over the base. A planar arm cannot pass a point from one side of
    // its chain to the other except around its free end, so a task is
    // feasible when folding the outer joints lets the obstacle pass outside
    // the tip: the depth is a fraction of the last link. A crossing obstacle
    // moves tangentially (perpendicular to the base–obstacle line, either
    // way) through that point at s·T and rests from T on.
    let s = rng.random_range(0.35..0.65);
    let mid: Vec<f64> = (0..n).map(|i| start[i] + s * (goal[i] - start[i])).collect();
    let tip = point_on_arm(&length, &mid, n - 1, 1.0);
    if tip.norm() < 0.4 * reach {
        return Err("the arm is folded at mid-path: no room for the obstacle".into());
    }
    let depth = rng.random_range(-0.05..0.5) * length[n - 1];
    let p = tip * (1.0 - depth / tip.norm());
    let radius = rng.random_range(0.02..0.04);
    let obstacle = match d.obstacle {
        ObstacleKind::Static => format!("at = [{:?}, {:?}]\nradius = {radius:?}\n", p.x, p.y),
        ObstacleKind::Crossing => {
            let travel = rng.random_range(0.3..0.7);
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let dir = Point::new(-p.y, p.x) / p.norm() * sign;
            let (a, b) = (p - dir * (travel * s), p + dir * (travel * (1.0 - s)));
            format!("at = [{:?}, {:?}]\nradius = {radius:?}\npath = [[{duration:?}, {:?}, {:?}]]\n", a.x, a.y, b.x, b.y)
        }
    };

    let mut t = String::new();
    let _ = writeln!(
        t,
        "name = \"random {seed}.{sub}: {n} links, {}, {} obstacle\"",
        if d.gravity { "vertical" } else { "horizontal" },
        d.obstacle.name()
    );
    let _ = writeln!(t, "\n[task]\nduration = {duration:?}");
    let _ = writeln!(t, "start = {{ q = {}, qd = {} }}", list(&start), list(&vec![0.0; n]));
    let _ = writeln!(t, "goal = {{ q = {}, qd = {} }}", list(&goal), list(&vec![0.0; n]));
    let _ = writeln!(t, "w_u = 1.0\nw_e = 0.0");
    let _ = writeln!(t, "\n[[obstacle]]\n{obstacle}");
    let nodes = (8.0 * duration).round() as usize;
    let _ = writeln!(t, "[solver]\nmethod = \"trapezoidal\"\nnodes = {nodes}\ntolerance = 1e-6\n");
    let _ = writeln!(t, "[rhc]\nprediction = 0.6\ncontrol = 0.3\nnodes = 16\n");
    let _ = writeln!(t, "[run]\nduration = {:?}\n", duration + 2.0);
    let _ = writeln!(t, "[arm]\nname = \"random {n}-link\"\ngravity = {:?}", if d.gravity { G } else { 0.0 });
    for i in 0..n {
        let (l, m) = (length[i], mass[i]);
        let b = rng.random_range(0.06..0.1) * l;
        let qd = rng.random_range(3.0..6.0);
        let _ = writeln!(
            t,
            "\n[[arm.link]]\nlength = {l:?}\nmass = {m:?}\ninertia = {:?}\ncom = {:?}",
            m * l * l / 12.0,
            0.5 * l
        );
        let _ = writeln!(t, "ellipse = {{ center = {:?}, a = {:?}, b = {b:?} }}", 0.5 * l, 0.55 * l);
        let _ = writeln!(
            t,
            "q = [{:?}, {:?}]\nqd = [{:?}, {qd:?}]\ntau = [{:?}, {:?}]",
            -q_lim[i], q_lim[i], -qd, -tau_lim[i], tau_lim[i]
        );
    }
    Ok(t)
}

/// The point `along` (fraction) of the way along link `link` at pose `q`.
fn point_on_arm(length: &[f64], q: &[f64], link: usize, along: f64) -> Point {
    let (mut p, mut phi) = (Point::new(0.0, 0.0), 0.0);
    for i in 0..=link {
        phi += q[i];
        let l = if i == link { along * length[i] } else { length[i] };
        p += Point::new(phi.cos(), phi.sin()) * l;
    }
    p
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}
