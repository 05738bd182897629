//! Time-varying LQR feedback gains along a planned trajectory.
//!
//! A plan gives nodes (t_k, q_k, q̇_k, τ_k). The controller's `planned-gains`
//! law tracks it with τ = τ_plan(t) + K(t)·[q_ref − q; q̇_ref − q̇]; this module
//! computes the K_k:
//!
//! 1. **Linearise** the forward dynamics q̈ = FD(q, q̇, τ) at every node with
//!    horizon-arm's exact (dual-number) derivatives:
//!    δẋ = A δx + B δτ,  A = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]],  B = [[0], [M⁻¹]],
//!    with x = (q, q̇) ∈ R^2n.
//! 2. **Discretise** on sub-steps: each node interval [t_k, t_k+1] is split into
//!    ⌈(t_k+1 − t_k)/step⌉ equal sub-steps h (`step` = `[controller] lqr_step`,
//!    default 2 ms, so that the gains suit a controller that applies them at
//!    1 kHz rather than once per node); on each, (A, B) are interpolated
//!    linearly between the two nodes (at the sub-step's midpoint) and held
//!    (zero-order hold, exponential to third order):
//!    A_d = I + Ah + (Ah)²/2 + (Ah)³/6,  B_d = h (I + Ah/2 + (Ah)²/6) B.
//! 3. **Backward Riccati** from P = Q at the last node:
//!    K = (R + B_dᵀ P B_d)⁻¹ B_dᵀ P A_d,   P ← Q + A_dᵀ P (A_d − B_d K),
//!    with Q = diag(w_q·I, w_q̇·I), R = w_r·I (`[controller] lqr_q`, `lqr_qd`,
//!    `lqr_r`; defaults 1e4, 10, 1). K_k is the gain of the sub-step that
//!    starts at node k (for the last node: of the sub-step that ends there).
//!
//! [`TvLqr::new`] allocates every buffer for up to `max_nodes` nodes;
//! [`TvLqr::compute`] allocates nothing (tests/gains_no_alloc.rs) and works
//! in dense row-major slices of at most 16 × 16. It runs after the solve (its
//! time is not part of the solve time, and a preempted solve never pays it);
//! the planner service records its wall time as `gains_us`.

use horizon_arm::{Arm, JointMatrix, Joints, MAX_LINKS};
use horizon_scenario::LqrWeights;

const MAX_NX: usize = 2 * MAX_LINKS;

/// Why no gains could be computed for a plan (the plan is then published
/// without gains and the controller falls back to PD).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GainsError {
    /// Fewer than 2 or more than `max_nodes` nodes, or slices of unequal length.
    BadNodes,
    /// Node times not strictly increasing or not finite.
    BadTimes,
    /// A non-finite linearisation (e.g. a singular mass matrix) or gain.
    NonFinite,
    /// R + BᵀPB was not positive definite.
    NotPositiveDefinite,
}

impl std::fmt::Display for GainsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            GainsError::BadNodes => "bad node count",
            GainsError::BadTimes => "node times not strictly increasing",
            GainsError::NonFinite => "non-finite linearisation or gain",
            GainsError::NotPositiveDefinite => "R + BᵀPB not positive definite",
        })
    }
}
impl std::error::Error for GainsError {}

/// Time-varying LQR along a plan, with all buffers preallocated.
pub struct TvLqr {
    arm: Arm,
    weights: LqrWeights,
    max_nodes: usize,
    /// Per node: ∂q̈/∂q, ∂q̈/∂q̇, M⁻¹.
    fq: Vec<JointMatrix>,
    fqd: Vec<JointMatrix>,
    minv: Vec<JointMatrix>,
    /// Gains, node k at `k * n * 2n`, each n × 2n row-major.
    gains: Vec<f64>,
    nodes: usize,
    w: Box<Work>,
}

type Square = [f64; MAX_NX * MAX_NX];

/// Scratch matrices (row-major, sized for 2n ≤ 16). Fixed-size arrays, so
/// that with n a compile-time constant (see [`TvLqr::backward`]) the
/// index checks fold away and the small loops unroll.
struct Work {
    a: Square,
    b: Square,
    e1: Square,
    e2: Square,
    e3: Square,
    ad: Square,
    gam: Square,
    bd: Square,
    p: Square,
    pa: Square,
    pb: Square,
    s: Square,
    g: Square,
    k: Square,
    t: Square,
}

impl Work {
    fn new() -> Box<Work> {
        let m = [0.0; MAX_NX * MAX_NX];
        Box::new(Work {
            a: m,
            b: m,
            e1: m,
            e2: m,
            e3: m,
            ad: m,
            gam: m,
            bd: m,
            p: m,
            pa: m,
            pb: m,
            s: m,
            g: m,
            k: m,
            t: m,
        })
    }
}

/// out (r × c) = a (r × inner) · b (inner × c).
#[inline(always)]
fn mm(a: &[f64], b: &[f64], out: &mut [f64], r: usize, inner: usize, c: usize) {
    for i in 0..r {
        for j in 0..c {
            let mut acc = 0.0;
            for l in 0..inner {
                acc += a[i * inner + l] * b[l * c + j];
            }
            out[i * c + j] = acc;
        }
    }
}

/// out (r × c) = aᵀ · b with a (inner × r), b (inner × c).
#[inline(always)]
fn mm_tn(a: &[f64], b: &[f64], out: &mut [f64], r: usize, inner: usize, c: usize) {
    for i in 0..r {
        for j in 0..c {
            let mut acc = 0.0;
            for l in 0..inner {
                acc += a[l * r + i] * b[l * c + j];
            }
            out[i * c + j] = acc;
        }
    }
}

/// In-place Cholesky of the SPD d × d matrix `s` (lower triangle).
#[inline(always)]
fn cholesky(s: &mut [f64], d: usize) -> bool {
    for j in 0..d {
        let mut diag = s[j * d + j];
        for l in 0..j {
            diag -= s[j * d + l] * s[j * d + l];
        }
        if !(diag > 0.0 && diag.is_finite()) {
            return false;
        }
        let ljj = diag.sqrt();
        s[j * d + j] = ljj;
        for i in j + 1..d {
            let mut v = s[i * d + j];
            for l in 0..j {
                v -= s[i * d + l] * s[j * d + l];
            }
            s[i * d + j] = v / ljj;
        }
    }
    true
}

/// Solves L Lᵀ X = G in place (G is d × c, row-major), L from [`cholesky`].
#[inline(always)]
fn cholesky_solve(l: &[f64], d: usize, g: &mut [f64], c: usize) {
    for col in 0..c {
        for i in 0..d {
            let mut v = g[i * c + col];
            for k in 0..i {
                v -= l[i * d + k] * g[k * c + col];
            }
            g[i * c + col] = v / l[i * d + i];
        }
        for i in (0..d).rev() {
            let mut v = g[i * c + col];
            for k in i + 1..d {
                v -= l[k * d + i] * g[k * c + col];
            }
            g[i * c + col] = v / l[i * d + i];
        }
    }
}

/// Continuous (A, B) at interpolation weight `w` between nodes k and k + 1.
#[inline(always)]
fn continuous(
    n: usize,
    fq: [&JointMatrix; 2],
    fqd: [&JointMatrix; 2],
    minv: [&JointMatrix; 2],
    w: f64,
    a: &mut [f64],
    b: &mut [f64],
) {
    let nx = 2 * n;
    a[..nx * nx].fill(0.0);
    b[..nx * n].fill(0.0);
    let lerp = |m: [&JointMatrix; 2], i: usize, j: usize| m[0][(i, j)] * (1.0 - w) + m[1][(i, j)] * w;
    for i in 0..n {
        a[i * nx + n + i] = 1.0;
        for j in 0..n {
            a[(n + i) * nx + j] = lerp(fq, i, j);
            a[(n + i) * nx + n + j] = lerp(fqd, i, j);
            b[(n + i) * n + j] = lerp(minv, i, j);
        }
    }
}

/// Zero-order-hold discretisation over h (exponential to third order):
/// A_d = I + Ah + (Ah)²/2 + (Ah)³/6, B_d = h (I + Ah/2 + (Ah)²/6) B.
#[inline(always)]
fn discretise(n: usize, h: f64, w: &mut Work) {
    let nx = 2 * n;
    let q = nx * nx;
    for i in 0..q {
        w.e1[i] = w.a[i] * h;
    }
    mm(&w.e1, &w.e1, &mut w.e2, nx, nx, nx);
    mm(&w.e2, &w.e1, &mut w.e3, nx, nx, nx);
    for i in 0..nx {
        for j in 0..nx {
            let id = if i == j { 1.0 } else { 0.0 };
            let x = i * nx + j;
            w.ad[x] = id + w.e1[x] + w.e2[x] / 2.0 + w.e3[x] / 6.0;
            w.gam[x] = h * (id + w.e1[x] / 2.0 + w.e2[x] / 6.0);
        }
    }
    mm(&w.gam, &w.b, &mut w.bd, nx, nx, n);
}

/// One backward Riccati step on (w.ad, w.bd): K into w.k, P updated in w.p.
#[inline(always)]
fn riccati_step(n: usize, wt: &LqrWeights, w: &mut Work) -> Result<(), GainsError> {
    let nx = 2 * n;
    mm(&w.p, &w.ad, &mut w.pa, nx, nx, nx); // P A
    mm(&w.p, &w.bd, &mut w.pb, nx, nx, n); // P B
    mm_tn(&w.bd, &w.pb, &mut w.s, n, nx, n); // Bᵀ P B
    for i in 0..n {
        w.s[i * n + i] += wt.r;
    }
    mm_tn(&w.bd, &w.pa, &mut w.g, n, nx, nx); // Bᵀ P A
    if !cholesky(&mut w.s, n) {
        return Err(GainsError::NotPositiveDefinite);
    }
    w.k[..n * nx].copy_from_slice(&w.g[..n * nx]);
    cholesky_solve(&w.s, n, &mut w.k, nx); // K = S⁻¹ Bᵀ P A
                                           // T = P A − P B K;  P = Q + Aᵀ T (symmetrised).
    mm(&w.pb, &w.k, &mut w.t, nx, n, nx);
    for i in 0..nx * nx {
        w.t[i] = w.pa[i] - w.t[i];
    }
    mm_tn(&w.ad, &w.t, &mut w.p, nx, nx, nx);
    for i in 0..nx {
        w.p[i * nx + i] += if i < n { wt.q } else { wt.qd };
        for j in 0..i {
            let avg = 0.5 * (w.p[i * nx + j] + w.p[j * nx + i]);
            w.p[i * nx + j] = avg;
            w.p[j * nx + i] = avg;
        }
    }
    if w.k[..n * nx].iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(GainsError::NonFinite)
    }
}

impl TvLqr {
    /// Allocates every buffer for plans of up to `max_nodes` nodes.
    pub fn new(arm: &Arm, weights: LqrWeights, max_nodes: usize) -> TvLqr {
        let n = arm.n();
        let max_nodes = max_nodes.max(2);
        TvLqr {
            arm: arm.clone(),
            weights,
            max_nodes,
            fq: vec![JointMatrix::zeros(); max_nodes],
            fqd: vec![JointMatrix::zeros(); max_nodes],
            minv: vec![JointMatrix::zeros(); max_nodes],
            gains: vec![0.0; max_nodes * n * 2 * n],
            nodes: 0,
            w: Work::new(),
        }
    }

    /// The LQR weights the gains are computed with.
    pub fn weights(&self) -> &LqrWeights {
        &self.weights
    }

    /// Number of nodes of the last successful [`TvLqr::compute`] (0: none).
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// K_k (n × 2n, row-major) of the last successful computation.
    pub fn gain(&self, k: usize) -> &[f64] {
        let n = self.arm.n();
        let g = n * 2 * n;
        &self.gains[k * g..(k + 1) * g]
    }

    /// Computes the gains along the plan (t relative or absolute, strictly
    /// increasing). Returns the number of Riccati sub-steps. No allocation.
    pub fn compute(&mut self, t: &[f64], q: &[Joints], qd: &[Joints], tau: &[Joints]) -> Result<usize, GainsError> {
        self.nodes = 0;
        let m = t.len();
        if m < 2 || m > self.max_nodes || q.len() != m || qd.len() != m || tau.len() != m {
            return Err(GainsError::BadNodes);
        }
        if !t.iter().all(|x| x.is_finite())
            || t.windows(2).any(|w| w[1].partial_cmp(&w[0]) != Some(core::cmp::Ordering::Greater))
        {
            return Err(GainsError::BadTimes);
        }
        let n = self.arm.n();
        for k in 0..m {
            let d = self.arm.forward_dynamics_derivatives(&q[k], &qd[k], &tau[k]);
            let finite = |a: &JointMatrix| (0..n).all(|i| (0..n).all(|j| a[(i, j)].is_finite()));
            if !(finite(&d.dq) && finite(&d.dqd) && finite(&d.dtau)) {
                return Err(GainsError::NonFinite);
            }
            self.fq[k] = d.dq;
            self.fqd[k] = d.dqd;
            self.minv[k] = d.dtau;
        }
        // n as a compile-time constant: the matrix loops below are at most
        // 16 × 16 and run ~300 times per plan (3-4× faster than with n
        // known only at run time).
        let steps = match n {
            1 => self.backward::<1>(t),
            2 => self.backward::<2>(t),
            3 => self.backward::<3>(t),
            4 => self.backward::<4>(t),
            5 => self.backward::<5>(t),
            6 => self.backward::<6>(t),
            7 => self.backward::<7>(t),
            8 => self.backward::<8>(t),
            _ => unreachable!("Arm::new refuses more than MAX_LINKS links"),
        }?;
        self.nodes = m;
        Ok(steps)
    }

    /// The backward Riccati sweep over all sub-steps for an N-link arm.
    fn backward<const N: usize>(&mut self, t: &[f64]) -> Result<usize, GainsError> {
        let (n, nx, m) = (N, 2 * N, t.len());
        let wt = self.weights;
        let w = &mut *self.w;
        w.p[..nx * nx].fill(0.0);
        for i in 0..nx {
            w.p[i * nx + i] = if i < n { wt.q } else { wt.qd };
        }
        let g = n * nx;
        let mut steps = 0;
        for k in (0..m - 1).rev() {
            let dt = t[k + 1] - t[k];
            let count = ((dt / wt.step).ceil() as usize).max(1);
            let h = dt / count as f64;
            for j in (0..count).rev() {
                let s = (j as f64 + 0.5) / count as f64;
                continuous(
                    n,
                    [&self.fq[k], &self.fq[k + 1]],
                    [&self.fqd[k], &self.fqd[k + 1]],
                    [&self.minv[k], &self.minv[k + 1]],
                    s,
                    &mut w.a,
                    &mut w.b,
                );
                discretise(n, h, w);
                riccati_step(n, &wt, w)?;
                steps += 1;
                if k == m - 2 && j == count - 1 {
                    self.gains[(m - 1) * g..m * g].copy_from_slice(&w.k[..g]);
                }
            }
            self.gains[k * g..(k + 1) * g].copy_from_slice(&w.k[..g]);
        }
        Ok(steps)
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use horizon_arm::{Ellipse, Limits, Link};
    use nalgebra::DMatrix;

    fn link(length: f64, mass: f64, inertia: f64, com: f64, tau: f64) -> Link {
        Link {
            length,
            mass,
            inertia,
            com,
            ellipse: Ellipse { center: length / 2.0, a: length / 2.0, b: 0.05 },
            q: Limits::new(-3.2, 3.2),
            qd: Limits::new(-10.0, 10.0),
            tau: Limits::new(-tau, tau),
        }
    }

    fn two_link(gravity: f64) -> Arm {
        Arm::thesis_two_link(gravity)
    }

    fn joints(v: &[f64]) -> Joints {
        Joints::from_fn(|i, _| v.get(i).copied().unwrap_or(0.0))
    }

    /// A plan that holds pose `q` for `duration` s on `m` nodes (τ = gravity).
    fn hold(arm: &Arm, q: &Joints, duration: f64, m: usize) -> (Vec<f64>, Vec<Joints>, Vec<Joints>, Vec<Joints>) {
        let t: Vec<f64> = (0..m).map(|k| duration * k as f64 / (m - 1) as f64).collect();
        let tau = arm.gravity_torque(q);
        (t, vec![*q; m], vec![Joints::zeros(); m], vec![tau; m])
    }

    /// One link, no gravity: q̈ = τ/J. The continuous LQR of a double
    /// integrator has K = [√(w_q/w_r), √((2J√(w_q w_r) + w_q̇)/w_r)]; the
    /// discrete gains on 0.5 ms sub-steps and a long horizon approach it.
    #[test]
    fn one_link_matches_the_analytic_double_integrator_lqr() {
        let arm = Arm::new(&[link(0.5, 2.0, 0.05, 0.25, 50.0)], 0.0).unwrap();
        let j = 0.05 + 2.0 * 0.25 * 0.25; // inertia about the joint
        let wt = LqrWeights { q: 400.0, qd: 4.0, r: 1.0, step: 0.0005 };
        let mut lqr = TvLqr::new(&arm, wt, 16);
        let (t, q, qd, tau) = hold(&arm, &joints(&[0.3]), 4.0, 16);
        lqr.compute(&t, &q, &qd, &tau).unwrap();
        let k = lqr.gain(0);
        let kp = (wt.q / wt.r).sqrt();
        let kd = ((2.0 * j * (wt.q * wt.r).sqrt() + wt.qd) / wt.r).sqrt();
        assert!((k[0] - kp).abs() / kp < 0.01, "kp {} vs {kp}", k[0]);
        assert!((k[1] - kd).abs() / kd < 0.01, "kd {} vs {kd}", k[1]);
        // At the end of the horizon P = Q: the gain is smaller there.
        assert!(lqr.gain(15)[0] < k[0]);
    }

    fn closed_loop_matrices(lqr: &TvLqr, arm: &Arm, q: &Joints, tau: &Joints, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = arm.n();
        let nx = 2 * n;
        let d = arm.forward_dynamics_derivatives(q, &Joints::zeros(), tau);
        let mut w = Work::new();
        continuous(n, [&d.dq, &d.dq], [&d.dqd, &d.dqd], [&d.dtau, &d.dtau], 0.0, &mut w.a, &mut w.b);
        let a = DMatrix::from_row_slice(nx, nx, &w.a[..nx * nx]);
        let b = DMatrix::from_row_slice(nx, n, &w.b[..nx * n]);
        discretise(n, h, &mut w);
        let ad = DMatrix::from_row_slice(nx, nx, &w.ad[..nx * nx]);
        let bd = DMatrix::from_row_slice(nx, n, &w.bd[..nx * n]);
        let k = DMatrix::from_row_slice(n, nx, lqr.gain(0));
        (&a - &b * &k, &ad - &bd * &k)
    }

    /// The Riccati gains stabilise the linearised arm: with gravity (an
    /// unstable linearisation about an extended pose), the open loop has an
    /// eigenvalue with positive real part, the closed loop A − BK only
    /// negative ones, and the discrete closed loop A_d − B_d K a spectral
    /// radius below 1.
    #[test]
    fn riccati_gains_stabilise_the_linearised_arm() {
        for (gravity, pose) in [(9.81, [1.2, 0.3]), (0.0, [0.0, std::f64::consts::FRAC_PI_3]), (9.81, [-0.4, 1.5])] {
            let arm = two_link(gravity);
            let wt = LqrWeights::default();
            let q = joints(&pose);
            let (t, qs, qd, tau) = hold(&arm, &q, 2.0, 16);
            let mut lqr = TvLqr::new(&arm, wt, 16);
            let steps = lqr.compute(&t, &qs, &qd, &tau).unwrap();
            assert_eq!(steps, 15 * (((2.0 / 15.0) / wt.step).ceil() as usize));
            let (acl, adcl) =
                closed_loop_matrices(&lqr, &arm, &q, &tau[0], (2.0 / 15.0) / ((2.0 / 15.0) / wt.step).ceil());
            let re_max = acl.complex_eigenvalues().iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
            assert!(re_max < -0.5, "g={gravity}: continuous closed loop not stable: max Re {re_max}");
            let rho = adcl.complex_eigenvalues().iter().map(|e| e.norm()).fold(0.0, f64::max);
            assert!(rho < 1.0 - 1e-4, "g={gravity}: discrete spectral radius {rho}");
            if gravity != 0.0 {
                let n = 2;
                let d = arm.forward_dynamics_derivatives(&q, &Joints::zeros(), &tau[0]);
                let mut w = Work::new();
                continuous(n, [&d.dq, &d.dq], [&d.dqd, &d.dqd], [&d.dtau, &d.dtau], 0.0, &mut w.a, &mut w.b);
                let a = DMatrix::from_row_slice(4, 4, &w.a[..16]);
                let open = a.complex_eigenvalues().iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
                assert!(open > 0.1, "the open loop should be unstable here: {open}");
            }
        }
    }

    /// Along a moving plan the cost-to-go decreases: simulating the
    /// linearised discrete closed loop from a deviation, the deviation
    /// shrinks by orders of magnitude over the horizon while the open loop
    /// does not shrink it.
    #[test]
    fn deviation_decays_along_a_moving_plan() {
        let arm = two_link(9.81);
        let m = 16;
        let dur = 0.6;
        let t: Vec<f64> = (0..m).map(|k| dur * k as f64 / (m - 1) as f64).collect();
        let q: Vec<Joints> = t.iter().map(|&s| joints(&[0.2 + 0.8 * s, 0.9 - 0.5 * s])).collect();
        let qd: Vec<Joints> = t.iter().map(|_| joints(&[0.8, -0.5])).collect();
        let tau: Vec<Joints> = (0..m).map(|k| arm.inverse_dynamics(&q[k], &qd[k], &Joints::zeros())).collect();
        let mut lqr = TvLqr::new(&arm, LqrWeights::default(), m);
        lqr.compute(&t, &q, &qd, &tau).unwrap();
        let (n, nx) = (2, 4);
        let x0 = [0.05, -0.05, 0.2, 0.1];
        let mut x = x0;
        let mut xo = x0;
        let h = 1e-3;
        let steps = (dur / h) as usize;
        for s in 0..steps {
            let ts = s as f64 * h;
            let k = (t.partition_point(|&tk| tk <= ts).max(1) - 1).min(m - 2);
            let wgt = ((ts - t[k]) / (t[k + 1] - t[k])).clamp(0.0, 1.0);
            let mut w = Work::new();
            let (a, b) = (&mut w.a, &mut w.b);
            continuous(
                n,
                [&lqr.fq[k], &lqr.fq[k + 1]],
                [&lqr.fqd[k], &lqr.fqd[k + 1]],
                [&lqr.minv[k], &lqr.minv[k + 1]],
                wgt,
                a,
                b,
            );
            discretise(n, h, &mut w);
            let mut u = [0.0; 2];
            for r in 0..n {
                for c in 0..nx {
                    let kk = lqr.gain(k)[r * nx + c] * (1.0 - wgt) + lqr.gain(k + 1)[r * nx + c] * wgt;
                    u[r] -= kk * x[c];
                }
            }
            let step = |x: &[f64; 4], u: &[f64; 2]| {
                let mut y = [0.0; 4];
                for i in 0..nx {
                    for j in 0..nx {
                        y[i] += w.ad[i * nx + j] * x[j];
                    }
                    for j in 0..n {
                        y[i] += w.bd[i * n + j] * u[j];
                    }
                }
                y
            };
            x = step(&x, &u);
            xo = step(&xo, &[0.0, 0.0]);
        }
        let norm = |v: &[f64; 4]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
        assert!(norm(&x) < 0.05 * norm(&x0), "closed loop: {x:?}");
        assert!(norm(&xo) > 0.5 * norm(&x0), "open loop should not decay by itself: {xo:?}");
    }

    /// Every arm size the dispatch covers (n = 1…8) gets finite gains that
    /// make the discrete closed loop at the first node stable.
    #[test]
    fn gains_for_every_arm_size_stabilise() {
        for n in 1..=MAX_LINKS {
            let links: Vec<Link> = (0..n).map(|_| link(0.3, 2.0, 0.02, 0.15, 200.0)).collect();
            let arm = Arm::new(&links, 9.81).unwrap();
            let q = Joints::from_fn(|i, _| if i < n { 0.3 + 0.1 * i as f64 } else { 0.0 });
            let wt = LqrWeights::default();
            // A 2 s horizon: long enough for the gains at node 0 to settle
            // near the infinite-horizon LQR for every n (with 0.6 s the
            // heavy 8-link chain's are not yet stabilising: ρ = 1.0005).
            let (t, qs, qd, tau) = hold(&arm, &q, 2.0, 16);
            let mut lqr = TvLqr::new(&arm, wt, 16);
            lqr.compute(&t, &qs, &qd, &tau).unwrap_or_else(|e| panic!("n = {n}: {e}"));
            assert!(lqr.gain(0).iter().all(|g| g.is_finite()), "n = {n}");
            let h = (2.0 / 15.0) / ((2.0 / 15.0) / wt.step).ceil();
            let (_, adcl) = closed_loop_matrices(&lqr, &arm, &q, &tau[0], h);
            let rho = adcl.complex_eigenvalues().iter().map(|e| e.norm()).fold(0.0, f64::max);
            assert!(rho < 1.0, "n = {n}: discrete spectral radius {rho}");
        }
    }

    #[test]
    fn bad_plans_are_refused() {
        let arm = two_link(0.0);
        let mut lqr = TvLqr::new(&arm, LqrWeights::default(), 8);
        let (t, q, qd, tau) = hold(&arm, &joints(&[0.0, 1.0]), 1.0, 8);
        assert_eq!(lqr.compute(&t[..1], &q[..1], &qd[..1], &tau[..1]), Err(GainsError::BadNodes));
        let (t9, q9, qd9, tau9) = hold(&arm, &joints(&[0.0, 1.0]), 1.0, 9);
        assert_eq!(lqr.compute(&t9, &q9, &qd9, &tau9), Err(GainsError::BadNodes));
        let mut tb = t.clone();
        tb[3] = tb[2];
        assert_eq!(lqr.compute(&tb, &q, &qd, &tau), Err(GainsError::BadTimes));
        let mut qb = q.clone();
        qb[2][0] = f64::NAN;
        assert_eq!(lqr.compute(&t, &qb, &qd, &tau), Err(GainsError::NonFinite));
        assert_eq!(lqr.nodes(), 0);
        assert!(lqr.compute(&t, &q, &qd, &tau).is_ok());
        assert_eq!(lqr.nodes(), 8);
    }
}
