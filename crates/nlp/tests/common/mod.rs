//! Test problems shared by the integration tests. None of the callbacks
//! allocates (the no-allocation test relies on that).
#![allow(dead_code)]

use horizon_nlp::NlpProblem;

const INF: f64 = f64::INFINITY;

/// Hock-Schittkowski 71 (the IPOPT tutorial problem). Optimum 17.0140173.
pub struct Hs071;

impl NlpProblem for Hs071 {
    fn num_vars(&self) -> usize {
        4
    }
    fn num_cons(&self) -> usize {
        2
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(1.0);
        xu.fill(5.0);
        gl[0] = 25.0;
        gu[0] = INF;
        gl[1] = 40.0;
        gu[1] = 40.0;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..2).flat_map(|r| (0..4).map(move |c| (r, c))).collect()
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        (0..4).flat_map(|r| (0..=r).map(move |c| (r, c))).collect()
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] * x[3] + x[3] * (x[0] + x[1] + x[2]);
        g[1] = x[0] * x[3];
        g[2] = x[0] * x[3] + 1.0;
        g[3] = x[0] * (x[0] + x[1] + x[2]);
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] * x[1] * x[2] * x[3];
        g[1] = x.iter().map(|v| v * v).sum();
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        v[0] = x[1] * x[2] * x[3];
        v[1] = x[0] * x[2] * x[3];
        v[2] = x[0] * x[1] * x[3];
        v[3] = x[0] * x[1] * x[2];
        for j in 0..4 {
            v[4 + j] = 2.0 * x[j];
        }
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) {
        // Order: (0,0) (1,0) (1,1) (2,0) (2,1) (2,2) (3,0) (3,1) (3,2) (3,3)
        v[0] = s * 2.0 * x[3];
        v[1] = s * x[3];
        v[2] = 0.0;
        v[3] = s * x[3];
        v[4] = 0.0;
        v[5] = 0.0;
        v[6] = s * (2.0 * x[0] + x[1] + x[2]);
        v[7] = s * x[0];
        v[8] = s * x[0];
        v[9] = 0.0;
        v[1] += l[0] * x[2] * x[3];
        v[3] += l[0] * x[1] * x[3];
        v[4] += l[0] * x[0] * x[3];
        v[6] += l[0] * x[1] * x[2];
        v[7] += l[0] * x[0] * x[2];
        v[8] += l[0] * x[0] * x[1];
        v[0] += l[1] * 2.0;
        v[2] += l[1] * 2.0;
        v[5] += l[1] * 2.0;
        v[9] += l[1] * 2.0;
    }
}

/// Rosenbrock, optionally with bounds `x_lo <= x <= x_hi`.
pub struct Rosenbrock {
    pub lo: [f64; 2],
    pub hi: [f64; 2],
}

impl NlpProblem for Rosenbrock {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_cons(&self) -> usize {
        0
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], _: &mut [f64], _: &mut [f64]) {
        xl.copy_from_slice(&self.lo);
        xu.copy_from_slice(&self.hi);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 0), (1, 1)]
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = -2.0 * (1.0 - x[0]) - 400.0 * x[0] * (x[1] - x[0] * x[0]);
        g[1] = 200.0 * (x[1] - x[0] * x[0]);
    }
    fn constraints(&mut self, _: &[f64], _: &mut [f64]) {}
    fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) {}
    fn hessian_values(&mut self, x: &[f64], s: f64, _: &[f64], v: &mut [f64]) {
        v[0] = s * (2.0 - 400.0 * (x[1] - 3.0 * x[0] * x[0]));
        v[1] = s * (-400.0 * x[0]);
        v[2] = s * 200.0;
    }
}

/// Generic small dense problem from closures-free function pointers:
/// quadratic objective 0.5 xᵀQx + cᵀx with general nonlinear constraints
/// would need more machinery; the problems below are written out directly.
///
/// minimise −x² on [−1, 2] (concave: needs inertia correction).
pub struct Concave;

impl NlpProblem for Concave {
    fn num_vars(&self) -> usize {
        1
    }
    fn num_cons(&self) -> usize {
        0
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], _: &mut [f64], _: &mut [f64]) {
        xl[0] = -1.0;
        xu[0] = 2.0;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0)]
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        -x[0] * x[0]
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = -2.0 * x[0];
    }
    fn constraints(&mut self, _: &[f64], _: &mut [f64]) {}
    fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) {}
    fn hessian_values(&mut self, _: &[f64], s: f64, _: &[f64], v: &mut [f64]) {
        v[0] = -2.0 * s;
    }
}

/// minimise −x₀x₁ subject to x₀² + x₁² = 2. Local (and global) optima
/// (1, 1) and (−1, −1) with f = −1, λ = 1/2. The Hessian of the Lagrangian
/// [[2λ, −1], [−1, 2λ]] is indefinite for small λ.
pub struct SaddleCircle;

impl NlpProblem for SaddleCircle {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_cons(&self) -> usize {
        1
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(-INF);
        xu.fill(INF);
        gl[0] = 2.0;
        gu[0] = 2.0;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 0), (1, 1)]
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        -x[0] * x[1]
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = -x[1];
        g[1] = -x[0];
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] * x[0] + x[1] * x[1];
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        v[0] = 2.0 * x[0];
        v[1] = 2.0 * x[1];
    }
    fn hessian_values(&mut self, _: &[f64], s: f64, l: &[f64], v: &mut [f64]) {
        v[0] = 2.0 * l[0];
        v[1] = -s;
        v[2] = 2.0 * l[0];
    }
}

/// HS 7: minimise ln(1 + x₀²) − x₁ s.t. (1 + x₀²)² + x₁² = 4.
/// Optimum (0, √3), f = −√3.
pub struct Hs7;

impl NlpProblem for Hs7 {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_cons(&self) -> usize {
        1
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(-INF);
        xu.fill(INF);
        gl[0] = 4.0;
        gu[0] = 4.0;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 1)]
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (1.0 + x[0] * x[0]).ln() - x[1]
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = 2.0 * x[0] / (1.0 + x[0] * x[0]);
        g[1] = -1.0;
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = (1.0 + x[0] * x[0]).powi(2) + x[1] * x[1];
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        v[0] = 4.0 * x[0] * (1.0 + x[0] * x[0]);
        v[1] = 2.0 * x[1];
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) {
        let t = 1.0 + x[0] * x[0];
        v[0] = s * (2.0 * (1.0 - x[0] * x[0]) / (t * t)) + l[0] * (4.0 + 12.0 * x[0] * x[0]);
        v[1] = 2.0 * l[0];
    }
}

/// HS 6: minimise (1 − x₀)² s.t. 10(x₁ − x₀²) = 0. Optimum (1, 1), f = 0.
pub struct Hs6;

impl NlpProblem for Hs6 {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_cons(&self) -> usize {
        1
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(-INF);
        xu.fill(INF);
        gl[0] = 0.0;
        gu[0] = 0.0;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0)]
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (1.0 - x[0]).powi(2)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = -2.0 * (1.0 - x[0]);
        g[1] = 0.0;
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = 10.0 * (x[1] - x[0] * x[0]);
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        v[0] = -20.0 * x[0];
        v[1] = 10.0;
    }
    fn hessian_values(&mut self, _: &[f64], s: f64, l: &[f64], v: &mut [f64]) {
        v[0] = 2.0 * s - 20.0 * l[0];
    }
}

/// minimise ‖x − (1, 2, 3)‖² s.t. x₀ + x₁ + x₂ = 3, x₀ − x₁ >= 1.
/// Solution (1, 0, 2), f = 5, λ = (2, −2) (IPOPT signs).
pub struct EqIneqQp;

impl NlpProblem for EqIneqQp {
    fn num_vars(&self) -> usize {
        3
    }
    fn num_cons(&self) -> usize {
        2
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(-INF);
        xu.fill(INF);
        gl[0] = 3.0;
        gu[0] = 3.0;
        gl[1] = 1.0;
        gu[1] = INF;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1), (0, 2), (1, 0), (1, 1)]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 1), (2, 2)]
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2) + (x[2] - 3.0).powi(2)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = 2.0 * (x[0] - 1.0);
        g[1] = 2.0 * (x[1] - 2.0);
        g[2] = 2.0 * (x[2] - 3.0);
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] + x[1] + x[2];
        g[1] = x[0] - x[1];
    }
    fn jacobian_values(&mut self, _: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[1.0, 1.0, 1.0, 1.0, -1.0]);
    }
    fn hessian_values(&mut self, _: &[f64], s: f64, _: &[f64], v: &mut [f64]) {
        v.fill(2.0 * s);
    }
}

/// Hanging chain: nodes (x_k, y_k), k = 0..=N, ends fixed at (0, 0) and
/// (1, 0) by bounds, N links of length L = len/N (equalities
/// (Δx)² + (Δy)² = L²), minimise the potential Σ y_k. Variables are
/// interleaved [x_0, y_0, x_1, y_1, ...].
pub struct Chain {
    pub links: usize,
    pub length: f64,
}

impl Chain {
    pub fn straight_line(&self) -> Vec<f64> {
        let n = self.links;
        let mut x = vec![0.0; 2 * (n + 1)];
        for k in 0..=n {
            x[2 * k] = k as f64 / n as f64;
            x[2 * k + 1] = 0.0;
        }
        x
    }
    /// Straight line with a small sag `y = −amp sin(πt)`. (With exactly
    /// y = 0 the link constraints have no y-derivatives at all, a degenerate
    /// start.)
    pub fn sagging_line(&self, amp: f64) -> Vec<f64> {
        let mut x = self.straight_line();
        let n = self.links;
        for k in 0..=n {
            x[2 * k + 1] = -amp * (std::f64::consts::PI * k as f64 / n as f64).sin();
        }
        x
    }
    fn l2(&self) -> f64 {
        let l = self.length / self.links as f64;
        l * l
    }
}

impl NlpProblem for Chain {
    fn num_vars(&self) -> usize {
        2 * (self.links + 1)
    }
    fn num_cons(&self) -> usize {
        self.links
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(-INF);
        xu.fill(INF);
        let n = self.links;
        xl[0] = 0.0;
        xu[0] = 0.0;
        xl[1] = 0.0;
        xu[1] = 0.0;
        xl[2 * n] = 1.0;
        xu[2 * n] = 1.0;
        xl[2 * n + 1] = 0.0;
        xu[2 * n + 1] = 0.0;
        gl.fill(self.l2());
        gu.fill(self.l2());
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::new();
        for i in 0..self.links {
            for c in 2 * i..2 * i + 4 {
                s.push((i, c));
            }
        }
        s
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        // Per link: blocks on (x_i, x_{i+1}) and (y_i, y_{i+1}); duplicates summed.
        let mut s = Vec::new();
        for i in 0..self.links {
            let (xi, yi, xj, yj) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
            s.push((xi, xi));
            s.push((xj, xi));
            s.push((xj, xj));
            s.push((yi, yi));
            s.push((yj, yi));
            s.push((yj, yj));
        }
        s
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        let l = self.length / self.links as f64;
        (0..=self.links).map(|k| x[2 * k + 1]).sum::<f64>() * l
    }
    fn gradient(&mut self, _: &[f64], g: &mut [f64]) {
        let l = self.length / self.links as f64;
        for k in 0..=self.links {
            g[2 * k] = 0.0;
            g[2 * k + 1] = l;
        }
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        for i in 0..self.links {
            let dx = x[2 * i + 2] - x[2 * i];
            let dy = x[2 * i + 3] - x[2 * i + 1];
            g[i] = dx * dx + dy * dy;
        }
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        for i in 0..self.links {
            let dx = x[2 * i + 2] - x[2 * i];
            let dy = x[2 * i + 3] - x[2 * i + 1];
            v[4 * i] = -2.0 * dx;
            v[4 * i + 1] = -2.0 * dy;
            v[4 * i + 2] = 2.0 * dx;
            v[4 * i + 3] = 2.0 * dy;
        }
    }
    fn hessian_values(&mut self, _: &[f64], _: f64, l: &[f64], v: &mut [f64]) {
        for i in 0..self.links {
            let t = 2.0 * l[i];
            v[6 * i..6 * i + 6].copy_from_slice(&[t, -t, t, t, -t, t]);
        }
    }
}

/// Point-mass (double integrator) trajectory in the plane from `start` to
/// `goal` (both fixed by bounds) with N steps of length h, states
/// (px, py, vx, vy), controls (ax, ay) bounded by `amax`, minimising
/// Σ |u|² h, with circular obstacles ‖p_k − c‖² >= r² at every node.
/// Dynamics: semi-implicit Euler written as nonlinear-free equalities plus
/// a mildly nonlinear drag term `−cd |v| v` to make them nonlinear.
/// Variables per node k: [px, py, vx, vy, ax, ay] (6), N+1 nodes.
pub struct PointMass {
    pub nodes: usize,
    pub h: f64,
    pub start: [f64; 4],
    pub goal: [f64; 4],
    pub amax: f64,
    pub drag: f64,
    pub obstacles: Vec<([f64; 2], f64)>,
}

pub const PM_NX: usize = 6;

impl PointMass {
    /// From rest at the origin to rest at (1, 0) over `nodes` nodes `h` apart.
    pub fn rest_to_rest(nodes: usize, h: f64, amax: f64, drag: f64, obstacles: Vec<([f64; 2], f64)>) -> PointMass {
        PointMass { nodes, h, start: [0.0, 0.0, 0.0, 0.0], goal: [1.0, 0.0, 0.0, 0.0], amax, drag, obstacles }
    }

    pub fn straight_line(&self) -> Vec<f64> {
        let n = self.nodes;
        let mut x = vec![0.0; PM_NX * n];
        for k in 0..n {
            let t = k as f64 / (n - 1) as f64;
            for d in 0..4 {
                x[PM_NX * k + d] = (1.0 - t) * self.start[d] + t * self.goal[d];
            }
        }
        x
    }
    fn ndyn(&self) -> usize {
        4 * (self.nodes - 1)
    }
    /// Obstacle constraint values ‖p_k − c‖² for all nodes and obstacles
    /// (row order: node-major).
    pub fn obstacle_values(&self, x: &[f64], out: &mut Vec<f64>) {
        out.clear();
        for k in 0..self.nodes {
            for (c, _) in &self.obstacles {
                let dx = x[PM_NX * k] - c[0];
                let dy = x[PM_NX * k + 1] - c[1];
                out.push(dx * dx + dy * dy);
            }
        }
    }
}

impl NlpProblem for PointMass {
    fn num_vars(&self) -> usize {
        PM_NX * self.nodes
    }
    fn num_cons(&self) -> usize {
        self.ndyn() + self.nodes * self.obstacles.len()
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        let n = self.nodes;
        for k in 0..n {
            for d in 0..4 {
                xl[PM_NX * k + d] = -INF;
                xu[PM_NX * k + d] = INF;
            }
            for d in 4..6 {
                xl[PM_NX * k + d] = -self.amax;
                xu[PM_NX * k + d] = self.amax;
            }
        }
        for d in 0..4 {
            xl[d] = self.start[d];
            xu[d] = self.start[d];
            xl[PM_NX * (n - 1) + d] = self.goal[d];
            xu[PM_NX * (n - 1) + d] = self.goal[d];
        }
        let nd = self.ndyn();
        gl[..nd].fill(0.0);
        gu[..nd].fill(0.0);
        let no = self.obstacles.len();
        for k in 0..n {
            for (o, (_, r)) in self.obstacles.iter().enumerate() {
                gl[nd + k * no + o] = r * r;
                gu[nd + k * no + o] = INF;
            }
        }
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::new();
        for k in 0..self.nodes - 1 {
            let (a, b) = (PM_NX * k, PM_NX * (k + 1));
            let r = 4 * k;
            // p' = p + h v' ; v' = v + h (a − cd |v| v)
            // row r+0: px_{k+1} − px_k − h vx_{k+1}
            s.extend_from_slice(&[(r, b), (r, a), (r, b + 2)]);
            s.extend_from_slice(&[(r + 1, b + 1), (r + 1, a + 1), (r + 1, b + 3)]);
            // row r+2: vx_{k+1} − vx_k − h (ax_k − cd |v_k| vx_k)
            s.extend_from_slice(&[(r + 2, b + 2), (r + 2, a + 2), (r + 2, a + 3), (r + 2, a + 4)]);
            s.extend_from_slice(&[(r + 3, b + 3), (r + 3, a + 2), (r + 3, a + 3), (r + 3, a + 5)]);
        }
        let nd = self.ndyn();
        let no = self.obstacles.len();
        for k in 0..self.nodes {
            for o in 0..no {
                s.push((nd + k * no + o, PM_NX * k));
                s.push((nd + k * no + o, PM_NX * k + 1));
            }
        }
        s
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::new();
        for k in 0..self.nodes {
            let a = PM_NX * k;
            s.push((a, a));
            s.push((a + 1, a + 1));
            s.push((a + 2, a + 2));
            s.push((a + 3, a + 2));
            s.push((a + 3, a + 3));
            s.push((a + 4, a + 4));
            s.push((a + 5, a + 5));
        }
        s
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (0..self.nodes).map(|k| x[PM_NX * k + 4].powi(2) + x[PM_NX * k + 5].powi(2)).sum::<f64>() * self.h
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g.fill(0.0);
        for k in 0..self.nodes {
            g[PM_NX * k + 4] = 2.0 * self.h * x[PM_NX * k + 4];
            g[PM_NX * k + 5] = 2.0 * self.h * x[PM_NX * k + 5];
        }
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        let (h, cd) = (self.h, self.drag);
        for k in 0..self.nodes - 1 {
            let (a, b) = (PM_NX * k, PM_NX * (k + 1));
            let (vx, vy) = (x[a + 2], x[a + 3]);
            let sp = (vx * vx + vy * vy + 1e-6).sqrt();
            g[4 * k] = x[b] - x[a] - h * x[b + 2];
            g[4 * k + 1] = x[b + 1] - x[a + 1] - h * x[b + 3];
            g[4 * k + 2] = x[b + 2] - vx - h * (x[a + 4] - cd * sp * vx);
            g[4 * k + 3] = x[b + 3] - vy - h * (x[a + 5] - cd * sp * vy);
        }
        let nd = self.ndyn();
        let no = self.obstacles.len();
        for k in 0..self.nodes {
            for (o, (c, _)) in self.obstacles.iter().enumerate() {
                let dx = x[PM_NX * k] - c[0];
                let dy = x[PM_NX * k + 1] - c[1];
                g[nd + k * no + o] = dx * dx + dy * dy;
            }
        }
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        let (h, cd) = (self.h, self.drag);
        let mut p = 0;
        for k in 0..self.nodes - 1 {
            let a = PM_NX * k;
            let (vx, vy) = (x[a + 2], x[a + 3]);
            let sp = (vx * vx + vy * vy + 1e-6).sqrt();
            // d(sp*vx)/dvx = sp + vx²/sp ; d(sp*vx)/dvy = vx vy / sp
            let dxx = sp + vx * vx / sp;
            let dxy = vx * vy / sp;
            let dyy = sp + vy * vy / sp;
            v[p..p + 3].copy_from_slice(&[1.0, -1.0, -h]);
            v[p + 3..p + 6].copy_from_slice(&[1.0, -1.0, -h]);
            v[p + 6..p + 10].copy_from_slice(&[1.0, -1.0 + h * cd * dxx, h * cd * dxy, -h]);
            v[p + 10..p + 14].copy_from_slice(&[1.0, h * cd * dxy, -1.0 + h * cd * dyy, -h]);
            p += 14;
        }
        for k in 0..self.nodes {
            for (c, _) in self.obstacles.iter() {
                v[p] = 2.0 * (x[PM_NX * k] - c[0]);
                v[p + 1] = 2.0 * (x[PM_NX * k + 1] - c[1]);
                p += 2;
            }
        }
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) {
        let (h, cd) = (self.h, self.drag);
        let nd = self.ndyn();
        let no = self.obstacles.len();
        for k in 0..self.nodes {
            let a = PM_NX * k;
            let mut obs = 0.0;
            for o in 0..no {
                obs += 2.0 * l[nd + k * no + o];
            }
            // Drag term Hessian: −h cd ∇²(sp v) weighted by λ rows 4k+2, 4k+3.
            let (mut hxx, mut hxy, mut hyy) = (0.0, 0.0, 0.0);
            if k + 1 < self.nodes {
                let (vx, vy) = (x[a + 2], x[a + 3]);
                let sp2 = vx * vx + vy * vy + 1e-6;
                let sp = sp2.sqrt();
                let sp3 = sp2 * sp;
                // f1 = sp vx: ∂²/∂vx² = (3 vx sp² − vx³)/sp³ ... computed directly:
                // ∂/∂vx (sp + vx²/sp) = vx/sp + 2vx/sp − vx³/sp³
                let f1xx = 3.0 * vx / sp - vx * vx * vx / sp3;
                let f1xy = vy / sp - vx * vx * vy / sp3;
                let f1yy = vx / sp - vx * vy * vy / sp3;
                let f2xx = vy / sp - vy * vx * vx / sp3;
                let f2xy = vx / sp - vx * vy * vy / sp3;
                let f2yy = 3.0 * vy / sp - vy * vy * vy / sp3;
                let (l1, l2) = (l[4 * k + 2], l[4 * k + 3]);
                let w = h * cd;
                hxx = w * (l1 * f1xx + l2 * f2xx);
                hxy = w * (l1 * f1xy + l2 * f2xy);
                hyy = w * (l1 * f1yy + l2 * f2yy);
            }
            let q = 7 * k;
            v[q] = obs;
            v[q + 1] = obs;
            v[q + 2] = hxx;
            v[q + 3] = hxy;
            v[q + 4] = hyy;
            v[q + 5] = 2.0 * h * s;
            v[q + 6] = 2.0 * h * s;
        }
    }
}
