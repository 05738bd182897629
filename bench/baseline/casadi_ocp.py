#!/usr/bin/env python3
"""CasADi + IPOPT baseline for horizon's optimal-control transcriptions.

Builds, from a horizon scenario file (DESIGN.md §2, §5), the OCP

    min  ½∫₀ᵀ W_u‖τ‖² + W_e‖p_tip(q) − p_ref(t)‖² dt
    s.t. M(q)q̈ + C(q,q̇)q̇ + g(q) = τ
         h_L(q(t), o_j(t)) ≥ 0  at the nodes and 3 extra check points per interval
         q, q̇, τ within the arm file's limits
         x(0) fixed; q(T), q̇(T) fixed where the scenario's goal gives them

and transcribes it with trapezoidal or Hermite-Simpson (separated) collocation, with the
dynamics either explicit (q̈ = M⁻¹(τ − Cq̇ − g) in the defects) or implicit (q̈ variables and
inverse-dynamics rows, horizon's form), and
solves it with IPOPT (tol 1e-6, MUMPS, exact Hessian) and times the
`solver(...)` calls only.  See README.md in this folder.

Usage:
    python3 bench/baseline/casadi_ocp.py --all --out bench/baseline/casadi_results.json
    python3 bench/baseline/casadi_ocp.py data/scenarios/s1.toml --method hermite-simpson
    python3 bench/baseline/casadi_ocp.py --selftest
    python3 bench/baseline/casadi_ocp.py --rhc-only
"""

import argparse
import datetime
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
import tomllib

# Single-threaded BLAS (the problems are tiny; threads only contend on a shared 2-core machine).
# Set these variables yourself to override.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import casadi as ca
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
SCENARIOS = [os.path.join(REPO, "data", "scenarios", f"s{i}.toml") for i in range(1, 7)]
EXP2 = os.path.join(REPO, "data", "experiments", "exp2.toml")
METHODS = ("trapezoidal", "hermite-simpson")
CHECK_S = (0.25, 0.5, 0.75)  # 3 extra check points per interval (fractions of the interval)
DENSE = 64  # dense post-solve sampling per interval (reporting only)


# ----------------------------------------------------------------------------
# Problem files
# ----------------------------------------------------------------------------

def load_toml(path):
    with open(path, "rb") as f:
        return tomllib.load(f)


def load_scenario(path):
    """Scenario (or experiment) file -> plain dict; arm path relative to the file."""
    s = load_toml(path)
    arm = s["arm"]
    if isinstance(arm, str):
        arm = load_toml(os.path.normpath(os.path.join(os.path.dirname(path), arm)))
    task = s["task"]
    obstacles = []
    for o in s.get("obstacle", []):
        obstacles.append({
            "at": [float(v) for v in o["at"]],
            "radius": float(o.get("radius", 0.0)),
            "path": [[float(v) for v in p] for p in o.get("path", [])],
        })
    return {
        "file": path,
        "name": s.get("name", os.path.basename(path)),
        "arm": arm,
        "task": task,
        "obstacles": obstacles,
        "solver": s.get("solver", {}),
        "rhc": s.get("rhc", {}),
    }


def obstacle_position(o, t):
    """Piecewise-linear obstacle motion: `at` at t = 0, then [t, x, y] points, held after the last."""
    pts = [(0.0, o["at"][0], o["at"][1])] + [tuple(p) for p in o["path"]]
    if t <= pts[0][0]:
        return np.array(pts[0][1:])
    for (t0, x0, y0), (t1, x1, y1) in zip(pts, pts[1:]):
        if t <= t1:
            s = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
            return np.array([x0 + s * (x1 - x0), y0 + s * (y1 - y0)])
    return np.array(pts[-1][1:])


# ----------------------------------------------------------------------------
# Planar serial-chain model (general n), symbolic in CasADi
# ----------------------------------------------------------------------------

class Arm:
    def __init__(self, arm_toml):
        links = arm_toml["link"]
        self.n = len(links)
        self.l = [float(k["length"]) for k in links]
        self.m = [float(k["mass"]) for k in links]
        self.I = [float(k["inertia"]) for k in links]
        self.com = [float(k["com"]) for k in links]
        self.ec = [float(k["ellipse"]["center"]) for k in links]
        self.ea = [float(k["ellipse"]["a"]) for k in links]
        self.eb = [float(k["ellipse"]["b"]) for k in links]
        self.qlim = [tuple(map(float, k["q"])) for k in links]
        self.qdlim = [tuple(map(float, k["qd"])) for k in links]
        self.taulim = [tuple(map(float, k["tau"])) for k in links]
        self.gravity = float(arm_toml.get("gravity", 0.0))
        self._build()

    # kinematics (works for SX, MX or floats via casadi ops)
    def frames(self, q):
        """Joint points p_L (L = 0..n, p_n = tip), link directions u_L, absolute angles φ_L."""
        p = [ca.vertcat(0, 0)]
        u, phi = [], []
        ang = 0
        for L in range(self.n):
            ang = ang + q[L]
            uL = ca.vertcat(ca.cos(ang), ca.sin(ang))
            phi.append(ang)
            u.append(uL)
            p.append(p[-1] + self.l[L] * uL)
        return p, u, phi

    def _build(self):
        n = self.n
        q = ca.SX.sym("q", n)
        qd = ca.SX.sym("qd", n)
        qdd = ca.SX.sym("qdd", n)
        tau = ca.SX.sym("tau", n)
        p, u, _ = self.frames(q)
        c = [p[k] + self.com[k] * u[k] for k in range(n)]  # link centres of mass
        # Composite form: ∂c_k/∂q_i = e_z × (c_k − p_i) for i ≤ k, so
        # M_ij = Σ_{k ≥ max(i,j)} m_k (c_k − p_i)·(c_k − p_j) + I_k.
        M = ca.SX.zeros(n, n)
        for i in range(n):
            for j in range(n):
                acc = 0
                for k in range(max(i, j), n):
                    acc = acc + self.m[k] * ca.dot(c[k] - p[i], c[k] - p[j]) + self.I[k]
                M[i, j] = acc
        # Coriolis matrix from the Christoffel symbols of M:
        # C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k
        dM = [ca.jacobian(M[:, j], q) for j in range(n)]  # dM[j][i, k] = ∂M_ij/∂q_k
        C = ca.SX.zeros(n, n)
        for i in range(n):
            for j in range(n):
                acc = 0
                for k in range(n):
                    acc = acc + 0.5 * (dM[j][i, k] + dM[k][i, j] - dM[k][j, i]) * qd[k]
                C[i, j] = acc
        # gravity along −y: V = Σ m_k g y_{c_k}, g(q) = ∂V/∂q
        V = 0
        for k in range(n):
            V = V + self.m[k] * self.gravity * c[k][1]
        G = ca.gradient(V, q) if self.gravity != 0.0 else ca.SX.zeros(n)
        bias = ca.mtimes(C, qd) + G
        qdd_fd = ca.solve(M, tau - bias)
        Mdot = ca.SX.zeros(n, n)
        for i in range(n):
            for j in range(n):
                Mdot[i, j] = ca.dot(ca.jacobian(M[i, j], q).T, qd)
        self.M = ca.Function("M", [q], [M])
        self.C = ca.Function("C", [q, qd], [C])
        self.Mdot = ca.Function("Mdot", [q, qd], [Mdot])
        self.fd = ca.Function("fd", [q, qd, tau], [qdd_fd])  # forward dynamics q̈
        self.id = ca.Function("id", [q, qd, qdd], [ca.mtimes(M, qdd) + bias])  # inverse dynamics τ
        self.tip = ca.Function("tip", [q], [p[n]])
        # clearance of every link from an obstacle o with radius r
        o = ca.SX.sym("o", 2)
        r = ca.SX.sym("r")
        hlist = []
        for L in range(n):
            centre = p[L] + self.ec[L] * u[L]  # joint_L + c_L·u_L
            v = ca.vertcat(-u[L][1], u[L][0])
            d = o - centre
            al, ac = ca.dot(d, u[L]), ca.dot(d, v)
            a2 = (self.ea[L] + r) ** 2
            b2 = (self.eb[L] + r) ** 2
            hlist.append(al ** 2 / a2 + ac ** 2 / b2 - 1)
        self.clear = ca.Function("clear", [q, o, r], [ca.vertcat(*hlist)])

    def centre_annulus(self, L):
        """Distances from the base that link L's ellipse centre can reach (joints unlimited)."""
        segs = self.l[:L] + [self.ec[L]]
        total = sum(segs)
        big = max(segs)
        return max(0.0, big - (total - big)), total

    def link_can_reach(self, L, o, t0, t1):
        """Conservative: can any point of link L's inflated ellipse reach the obstacle during [t0, t1]?"""
        rmin, rmax = self.centre_annulus(L)
        reach = max(self.ea[L], self.eb[L]) + o["radius"]
        # distance range of the obstacle from the base over [t0, t1] (polyline; sample finely)
        ts = np.linspace(t0, t1, 201)
        ds = [np.linalg.norm(obstacle_position(o, t)) for t in ts]
        ds += [np.linalg.norm(obstacle_position(o, p[0])) for p in o["path"] if t0 <= p[0] <= t1]
        return not (min(ds) > rmax + reach or max(ds) < rmin - reach)


def selftest(verbose=True):
    """Checks of the model; returns a dict (also stored in the results file)."""
    out = {}
    arm2 = Arm(load_toml(os.path.join(REPO, "data", "arms", "two-link.toml")))
    alpha, beta, delta = 0.835783364, 0.05194688, 0.028067364
    err2 = 0.0
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(-3, 3, 2)
        M = np.array(arm2.M(q))
        ref = np.array([[alpha + 2 * beta * math.cos(q[1]), delta + beta * math.cos(q[1])],
                        [delta + beta * math.cos(q[1]), delta]])
        err2 = max(err2, float(np.abs(M - ref).max()))
    out["two_link_M_vs_alpha_beta_delta_max_abs_err"] = err2
    for name in ("two-link", "three-link"):
        arm = Arm(load_toml(os.path.join(REPO, "data", "arms", f"{name}.toml")))
        sym_err, skew_err, min_eig, id_fd_err = 0.0, 0.0, float("inf"), 0.0
        for _ in range(20):
            q = rng.uniform(-3, 3, arm.n)
            qd = rng.uniform(-5, 5, arm.n)
            tau = rng.uniform(-5, 5, arm.n)
            M = np.array(arm.M(q))
            C = np.array(arm.C(q, qd))
            N = np.array(arm.Mdot(q, qd)) - 2 * C
            sym_err = max(sym_err, float(np.abs(M - M.T).max()))
            skew_err = max(skew_err, float(np.abs(N + N.T).max()))
            min_eig = min(min_eig, float(np.linalg.eigvalsh(M).min()))
            a = np.array(arm.fd(q, qd, tau)).ravel()
            id_fd_err = max(id_fd_err, float(np.abs(np.array(arm.id(q, qd, a)).ravel() - tau).max()))
        out[name] = {"M_symmetry_err": sym_err, "Mdot_minus_2C_skew_err": skew_err,
                     "min_eig_M": min_eig, "id_of_fd_err": id_fd_err}
    ok = (err2 < 1e-8 and all(out[k]["M_symmetry_err"] < 1e-10 and out[k]["Mdot_minus_2C_skew_err"] < 1e-9
                              and out[k]["min_eig_M"] > 0 and out[k]["id_of_fd_err"] < 1e-9
                              for k in ("two-link", "three-link")))
    out["ok"] = bool(ok)
    if verbose:
        print("selftest:", json.dumps(out, indent=1))
    return out


# ----------------------------------------------------------------------------
# Transcriptions
# ----------------------------------------------------------------------------

class Ocp:
    """The OCP of a scenario, possibly reshaped (receding-horizon step)."""

    def __init__(self, sc, duration=None, nodes=None, goal_hard=True, terminal=None,
                 obstacles=None, obstacle_offset_param=False, drop_passive=None):
        self.sc = sc
        self.arm = Arm(sc["arm"])
        t = sc["task"]
        self.T = float(duration if duration is not None else t["duration"])
        self.ref_T = float(t["duration"])
        self.N = int(nodes if nodes is not None else sc["solver"].get("nodes", 12))
        self.q0 = np.array(t["start"]["q"], float)
        self.qd0 = np.array(t["start"].get("qd", [0.0] * self.arm.n), float)
        goal = t.get("goal", {}) if goal_hard else {}
        self.qf = np.array(goal["q"], float) if "q" in goal else None
        self.qdf = np.array(goal["qd"], float) if "qd" in goal else None
        self.goal_q_soft = np.array(t["goal"]["q"], float) if "q" in t.get("goal", {}) else None
        self.w_u = float(t.get("w_u", 1.0))
        self.w_e = float(t.get("w_e", 0.0))
        self.ref = t.get("reference")
        self.terminal = terminal  # (W_T, W_V) soft terminal terms or None
        self.obstacles = obstacles if obstacles is not None else sc["obstacles"]
        self.offset_param = obstacle_offset_param  # obstacle positions + a parameter offset (2 per obstacle)
        self.drop_passive = DROP_PASSIVE if drop_passive is None else drop_passive

    def p_ref(self, t):
        r = self.ref
        if r is None or self.w_e == 0.0:
            return None
        assert r.get("profile", "cosine") == "cosine"
        fr, to = np.array(r["from"], float), np.array(r["to"], float)
        return fr + (to - fr) * (1 - math.cos(math.pi * t / self.ref_T)) / 2

    def running(self, t, q, tau):
        """Integrand ½(W_u‖τ‖² + W_e‖p_tip − p_ref‖²)."""
        L = 0.5 * self.w_u * ca.sumsqr(tau)
        pr = self.p_ref(t)
        if pr is not None:
            L = L + 0.5 * self.w_e * ca.sumsqr(self.arm.tip(q) - ca.DM(pr))
        return L


TRAP_INTERP = "quadratic"
# Keep every link's rows (DESIGN §2 as written; the reference objectives were measured so).
# --drop-passive drops links that provably cannot reach an obstacle in an interval.
DROP_PASSIVE = False


def trap_interp(q0, v0, q1, v1, a0, a1, s, h, kind=None):
    """q at fraction s of a trapezoidal interval.

    quadratic (default): Betts' interpolant — q̇ linear between the nodes, so
        q(s) = q_k + s h q̇_k + s² h/2 (q̇_{k+1} − q̇_k); it passes through q_k and q_{k+1}
        (by the trapezoidal defect) and is linear in the variables.
    linear: q(s) = (1 − s) q_k + s q_{k+1}.
    cubic: q̈ linear between nodes, integrated twice from the left node:
        q(s) = q_k + s h q̇_k + s² h²/2 (q̈_k + (q̈_{k+1} − q̈_k) s/3)  (does not end at q_{k+1}).
    """
    kind = kind or TRAP_INTERP
    if kind == "quadratic":
        return q0 + v0 * (s * h) + (v1 - v0) * (s * s * h / 2)
    if kind == "linear":
        return (1 - s) * q0 + s * q1
    if kind == "cubic":
        return q0 + v0 * (s * h) + (s * s * h * h / 2) * (a0 + (a1 - a0) * s / 3)
    raise ValueError(kind)


def build(ocp, method, dynamics="explicit", check_s=CHECK_S):
    """Transcribe `ocp`. Returns a dict with the nlp, bounds, guess and unpackers."""
    arm, n, N, T = ocp.arm, ocp.arm.n, ocp.N, ocp.T
    h = T / (N - 1)
    tk = [k * h for k in range(N)]
    hs = method == "hermite-simpson"
    implicit = dynamics == "implicit"

    w, lbw, ubw, w0 = [], [], [], []
    qlo = [a for a, _ in arm.qlim]; qhi = [b for _, b in arm.qlim]
    vlo = [a for a, _ in arm.qdlim]; vhi = [b for _, b in arm.qdlim]
    ulo = [a for a, _ in arm.taulim]; uhi = [b for _, b in arm.taulim]
    qg = ocp.qf if ocp.qf is not None else ocp.q0
    slope = (qg - ocp.q0) / T

    def newvar(name, size, lo, hi, guess):
        v = ca.SX.sym(name, size)
        w.append(v); lbw.extend(lo); ubw.extend(hi)
        w0.extend(np.clip(guess, lo, hi))
        return v

    def guess_q(t):
        return ocp.q0 + (qg - ocp.q0) * min(max(t / T, 0.0), 1.0)

    Q, V, U, A = [], [], [], []
    for k in range(N):
        qlo_k, qhi_k, vlo_k, vhi_k = list(qlo), list(qhi), list(vlo), list(vhi)
        if k == 0:
            qlo_k = qhi_k = list(ocp.q0); vlo_k = vhi_k = list(ocp.qd0)
        if k == N - 1:
            if ocp.qf is not None:
                qlo_k = qhi_k = list(ocp.qf)
            if ocp.qdf is not None:
                vlo_k = vhi_k = list(ocp.qdf)
        Q.append(newvar(f"q{k}", n, qlo_k, qhi_k, guess_q(tk[k])))
        V.append(newvar(f"qd{k}", n, vlo_k, vhi_k, slope))
        U.append(newvar(f"tau{k}", n, ulo, uhi, np.zeros(n)))
        if implicit:
            A.append(newvar(f"qdd{k}", n, [-ca.inf] * n, [ca.inf] * n, np.zeros(n)))
    Qm, Vm, Um, Am = [], [], [], []
    if hs:
        for k in range(N - 1):
            tm = tk[k] + h / 2
            Qm.append(newvar(f"qm{k}", n, qlo, qhi, guess_q(tm)))
            Vm.append(newvar(f"qdm{k}", n, vlo, vhi, slope))
            Um.append(newvar(f"taum{k}", n, ulo, uhi, np.zeros(n)))
            if implicit:
                Am.append(newvar(f"qddm{k}", n, [-ca.inf] * n, [ca.inf] * n, np.zeros(n)))

    # obstacle parameter (offset added to every obstacle position), for RHC re-solves
    nob = len(ocp.obstacles)
    P = ca.SX.sym("p", 2 * nob) if ocp.offset_param else ca.SX.sym("p", 0)

    g, lbg, ubg, kinds = [], [], [], []

    def add(expr, lo, hi, kind):
        g.append(expr); lbg.extend(lo); ubg.extend(hi); kinds.extend([kind] * expr.shape[0])

    def acc(k, mid=False):
        if implicit:
            return (Am if mid else A)[k]
        if mid:
            return arm.fd(Qm[k], Vm[k], Um[k])
        return arm.fd(Q[k], V[k], U[k])

    # dynamics
    if implicit:
        for k in range(N):
            add(arm.id(Q[k], V[k], A[k]) - U[k], [0] * n, [0] * n, "dyn")
        if hs:
            for k in range(N - 1):
                add(arm.id(Qm[k], Vm[k], Am[k]) - Um[k], [0] * n, [0] * n, "dyn")
    for k in range(N - 1):
        a0, a1 = acc(k), acc(k + 1)
        if not hs:
            add(Q[k + 1] - Q[k] - h / 2 * (V[k] + V[k + 1]), [0] * n, [0] * n, "dyn")
            add(V[k + 1] - V[k] - h / 2 * (a0 + a1), [0] * n, [0] * n, "dyn")
        else:
            am = acc(k, mid=True)
            # separated Hermite-Simpson: midpoint interpolation + Simpson quadrature
            add(Qm[k] - (Q[k] + Q[k + 1]) / 2 - h / 8 * (V[k] - V[k + 1]), [0] * n, [0] * n, "dyn")
            add(Vm[k] - (V[k] + V[k + 1]) / 2 - h / 8 * (a0 - a1), [0] * n, [0] * n, "dyn")
            add(Q[k + 1] - Q[k] - h / 6 * (V[k] + 4 * Vm[k] + V[k + 1]), [0] * n, [0] * n, "dyn")
            add(V[k + 1] - V[k] - h / 6 * (a0 + 4 * am + a1), [0] * n, [0] * n, "dyn")

    # interpolants of q between nodes (used for check points and dense checks)
    def q_interp_sym(k, s):
        if not hs:
            return trap_interp(Q[k], V[k], Q[k + 1], V[k + 1], acc(k), acc(k + 1), s, h)
        h00 = 2 * s ** 3 - 3 * s ** 2 + 1
        h10 = s ** 3 - 2 * s ** 2 + s
        h01 = -2 * s ** 3 + 3 * s ** 2
        h11 = s ** 3 - s ** 2
        return h00 * Q[k] + h10 * h * V[k] + h01 * Q[k + 1] + h11 * h * V[k + 1]

    def obst_at(j, t):
        pos = ca.DM(obstacle_position(ocp.obstacles[j], t))
        if ocp.offset_param:
            pos = pos + P[2 * j:2 * j + 2]
        return pos

    # clearance rows: nodes 1..N-1 (node 0 is fixed: checked up front), + check points
    active = {}
    for j, o in enumerate(ocp.obstacles):
        for k in range(N - 1):
            for L in range(n):
                active[(j, k, L)] = (not ocp.drop_passive) or ocp.offset_param or \
                    arm.link_can_reach(L, o, tk[k], tk[k + 1])
    rows_points = []  # (k, s) for each clearance point
    for k in range(N - 1):
        pts = [(k, s) for s in check_s] + [(k + 1, 0.0)]
        for (kk, s) in pts:
            qs = Q[kk] if s == 0.0 else q_interp_sym(kk, s)
            t = tk[kk] + s * h
            for j, o in enumerate(ocp.obstacles):
                hvec = arm.clear(qs, obst_at(j, t), o["radius"])
                for L in range(n):
                    if active[(j, k, L)]:
                        add(hvec[L], [0], [ca.inf], "clear_node" if s == 0.0 else "clear_check")
    # cost
    J = 0
    if not hs:
        for k in range(N):
            wk = h / 2 if k in (0, N - 1) else h
            J = J + wk * ocp.running(tk[k], Q[k], U[k])
    else:
        for k in range(N - 1):
            J = J + h / 6 * (ocp.running(tk[k], Q[k], U[k])
                             + 4 * ocp.running(tk[k] + h / 2, Qm[k], Um[k])
                             + ocp.running(tk[k + 1], Q[k + 1], U[k + 1]))
    if ocp.terminal is not None:
        WT, WV = ocp.terminal
        J = J + 0.5 * WT * ca.sumsqr(Q[-1] - ca.DM(ocp.goal_q_soft)) + 0.5 * WV * ca.sumsqr(V[-1])

    wv = ca.vertcat(*w)
    gv = ca.vertcat(*g)
    nlp = {"x": wv, "f": J, "g": gv, "p": P}
    unpack = ca.Function("unpack", [wv], [ca.horzcat(*Q), ca.horzcat(*V), ca.horzcat(*U)]
                         + ([ca.horzcat(*Qm), ca.horzcat(*Vm), ca.horzcat(*Um)] if hs else []))
    return {
        "nlp": nlp, "lbx": np.array(lbw), "ubx": np.array(ubw), "x0": np.array(w0),
        "lbg": np.array(lbg), "ubg": np.array(ubg), "kinds": kinds, "unpack": unpack,
        "h": h, "tk": tk, "hs": hs, "interp": TRAP_INTERP, "nx": wv.shape[0], "ng": gv.shape[0],
    }


def clearance_report(ocp, tr, x, p_offset=None):
    """Min clearance (all links, all obstacles) at nodes, at the check points (CHECK_S; None if
    there are none), and dense."""
    arm, n, N, h, tk = ocp.arm, ocp.arm.n, ocp.N, tr["h"], tr["tk"]
    parts = tr["unpack"](x)
    Q, V, U = np.array(parts[0]), np.array(parts[1]), np.array(parts[2])
    A = np.column_stack([np.array(arm.fd(Q[:, k], V[:, k], U[:, k])).ravel() for k in range(N)])

    def q_interp(k, s):
        if not tr["hs"]:
            return np.array(trap_interp(Q[:, k], V[:, k], Q[:, k + 1], V[:, k + 1], A[:, k], A[:, k + 1], s, h,
                                        tr["interp"])).ravel()
        h00 = 2 * s ** 3 - 3 * s ** 2 + 1; h10 = s ** 3 - 2 * s ** 2 + s
        h01 = -2 * s ** 3 + 3 * s ** 2; h11 = s ** 3 - s ** 2
        return h00 * Q[:, k] + h10 * h * V[:, k] + h01 * Q[:, k + 1] + h11 * h * V[:, k + 1]

    def hmin(q, t):
        best = float("inf")
        for j, o in enumerate(ocp.obstacles):
            pos = obstacle_position(o, t)
            if p_offset is not None:
                pos = pos + p_offset[2 * j:2 * j + 2]
            best = min(best, float(np.array(arm.clear(q, pos, o["radius"])).min()))
        return best

    if not ocp.obstacles:
        return {"min_clearance_nodes": None, "min_clearance_checks": None, "min_clearance_dense": None}
    nodes = min(hmin(Q[:, k], tk[k]) for k in range(N))
    checks = min((hmin(q_interp(k, s), tk[k] + s * h) for k in range(N - 1) for s in CHECK_S), default=None)
    dense = min(hmin(q_interp(k, s), tk[k] + s * h) for k in range(N - 1)
                for s in np.linspace(0, 1, DENSE + 1)[1:-1])
    dense = min(dense, nodes)
    return {"min_clearance_nodes": nodes, "min_clearance_checks": checks, "min_clearance_dense": dense}


JIT = False


def ipopt_opts(extra=None):
    o = {}
    if JIT:
        o.update({"jit": True, "compiler": "shell", "jit_cleanup": True,
                  "jit_options": {"flags": ["-O1"], "verbose": False}})
    o |= {"ipopt.tol": 1e-6, "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
         "record_time": True,
         "ipopt.linear_solver": "mumps"}
    if extra:
        o.update(extra)
    return o


def max_eq_violation(tr, gval):
    g = np.array(gval).ravel()
    lo, hi = tr["lbg"], tr["ubg"]
    viol = np.maximum(lo - g, 0) + np.maximum(g - hi, 0)
    eq = np.array([k == "dyn" for k in tr["kinds"]])
    return float(viol[eq].max()) if eq.any() else 0.0


# ----------------------------------------------------------------------------
# One-shot scenario solves
# ----------------------------------------------------------------------------

def f3(v):
    return "-" if v is None else f"{v:.3f}"


def g3(v):
    return "-" if v is None else f"{v:.3g}"


def solve_case(path, method, runs=7, dynamics="explicit", nodes=None, verbose=True):
    sc = load_scenario(path)
    ocp = Ocp(sc, nodes=nodes)
    start_clear = min(float(np.array(ocp.arm.clear(ocp.q0, obstacle_position(o, 0.0), o["radius"])).min())
                      for o in ocp.obstacles) if ocp.obstacles else None
    tb = time.perf_counter()
    tr = build(ocp, method, dynamics, check_s=CHECK_S)
    solver = ca.nlpsol("solver", "ipopt", tr["nlp"], ipopt_opts())
    build_ms = (time.perf_counter() - tb) * 1e3
    args = dict(x0=tr["x0"], lbx=tr["lbx"], ubx=tr["ubx"], lbg=tr["lbg"], ubg=tr["ubg"])
    times, cpu, ipopt_wall, iters, res, st = [], [], [], [], None, None
    for _ in range(runs):
        c0 = time.process_time()
        t0 = time.perf_counter()
        res = solver(**args)
        times.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
        st = solver.stats()
        ipopt_wall.append(1e3 * st.get("t_wall_total", float("nan")))
        iters.append(int(st["iter_count"]))
    x = np.array(res["x"]).ravel()
    cr = clearance_report(ocp, tr, x)
    rec = {
        "scenario": os.path.splitext(os.path.basename(path))[0].upper(),
        "file": os.path.relpath(path, REPO),
        "method": method,
        "dynamics": dynamics,
        "nodes": ocp.N,
        "status": st["return_status"],
        "success": bool(st["success"]),
        "objective": float(res["f"]),
        "iterations": iters[-1],
        "iterations_all_runs": iters,
        "solve_ms": {"median": statistics.median(times), "min": min(times), "max": max(times), "runs": runs},
        "ipopt_t_wall_total_ms": {"median": statistics.median(ipopt_wall), "min": min(ipopt_wall),
                                  "max": max(ipopt_wall)},
        "solve_cpu_ms": {"median": statistics.median(cpu), "min": min(cpu), "max": max(cpu)},
        "trapezoidal_interpolant": TRAP_INTERP if method == "trapezoidal" else "cubic Hermite",
        "drop_passive": ocp.drop_passive,
        "build_ms": build_ms,
        "num_vars": tr["nx"], "num_cons": tr["ng"],
        "num_clearance_rows": sum(k.startswith("clear") for k in tr["kinds"]),
        "check_points_per_interval": len(CHECK_S),
        "max_defect": max_eq_violation(tr, res["g"]),
        "start_clearance": start_clear,
        **cr,
        "max_violation_nodes": max(0.0, -cr["min_clearance_nodes"]) if cr["min_clearance_nodes"] is not None else 0.0,
        "max_violation_checks": max(0.0, -cr["min_clearance_checks"]) if cr["min_clearance_checks"] is not None else None,
        "max_violation_dense": max(0.0, -cr["min_clearance_dense"]) if cr["min_clearance_dense"] is not None else 0.0,
    }
    if verbose:
        print(f"  {rec['scenario']} {method:16s} N={ocp.N:3d} {rec['status']:22s} J={rec['objective']:.6g} "
              f"it={rec['iterations']:3d} solve={rec['solve_ms']['median']:.2f} ms "
              f"(ipopt {rec['ipopt_t_wall_total_ms']['median']:.2f}) "
              f"hmin nodes/checks/dense={g3(cr['min_clearance_nodes'])}/{g3(cr['min_clearance_checks'])}/"
              f"{g3(cr['min_clearance_dense'])}", flush=True)
    return rec


# ----------------------------------------------------------------------------
# Receding-horizon step baseline (Experiment 2)
# ----------------------------------------------------------------------------

def rhc_baseline(variant="static-t0.6", steps=100, step_m=0.002, warm_extra=None, dynamics="implicit",
                 verbose=True):
    """Experiment 2 shaped as one 16-node, 0.6 s trapezoidal horizon from the start state.

    variant "static-t0.6": the obstacle held at its t = 0.6 s position over the whole horizon
      (the brief's literal shape).
    variant "predicted": the obstacle on its scripted path over [0, 0.6] (at t = 0.6 it is at the
      same point).
    Between re-solves every obstacle position is moved by `step_m` along the obstacle's approach
    direction (from its t = 0 position towards its t = 0.6 position).
    """
    sc = load_scenario(EXP2)
    rhc = sc["rhc"]
    T, N = float(rhc.get("prediction", 0.6)), int(rhc.get("nodes", 16))
    o = sc["obstacles"][0]
    if variant == "static-t0.6":
        pos = obstacle_position(o, T)
        obst = [{"at": list(pos), "radius": o["radius"], "path": []}]
    else:
        obst = [dict(o)]
    a, b = obstacle_position(o, 0.0), obstacle_position(o, T)
    direction = (b - a) / np.linalg.norm(b - a)
    ocp = Ocp(sc, duration=T, nodes=N, goal_hard=False, terminal=(100.0, 10.0),
              obstacles=obst, obstacle_offset_param=True)
    start_clear = float(np.array(ocp.arm.clear(ocp.q0, obstacle_position(obst[0], 0.0), o["radius"])).min())
    tr = build(ocp, "trapezoidal", dynamics)
    cold = ca.nlpsol("cold", "ipopt", tr["nlp"], ipopt_opts())
    wopts = {"ipopt.warm_start_init_point": "yes"}
    if warm_extra:
        wopts.update(warm_extra)
    warm = ca.nlpsol("warm", "ipopt", tr["nlp"], ipopt_opts(wopts))
    base = dict(lbx=tr["lbx"], ubx=tr["ubx"], lbg=tr["lbg"], ubg=tr["ubg"])
    p = np.zeros(2)
    t0 = time.perf_counter()
    r = cold(x0=tr["x0"], p=p, **base)
    cold_ms = (time.perf_counter() - t0) * 1e3
    st = cold.stats()
    out = {
        "variant": variant, "dynamics": dynamics, "nodes": N, "horizon_s": T, "W_T": 100.0, "W_V": 10.0,
        "obstacle_t0": list(obstacle_position(obst[0], 0.0)), "obstacle_t06": list(obstacle_position(obst[0], T)),
        "step_m": step_m, "step_direction": list(direction), "steps": steps,
        "start_clearance": start_clear,
        "warm_options": wopts,
        "num_vars": tr["nx"], "num_cons": tr["ng"],
        "cold": {"status": st["return_status"], "success": bool(st["success"]), "objective": float(r["f"]),
                 "iterations": int(st["iter_count"]), "solve_ms": cold_ms,
                 "ipopt_t_wall_total_ms": 1e3 * st["t_wall_total"],
                 **clearance_report(ocp, tr, np.array(r["x"]).ravel(), p)},
    }
    if verbose:
        print(f"  RHC {variant}: start clearance {start_clear:.3f}; cold {st['return_status']} "
              f"J={float(r['f']):.5g} it={st['iter_count']} {cold_ms:.1f} ms", flush=True)
    times, cpu, ipw, its, statuses, objs, hmins = [], [], [], [], {}, [], []
    prev = r
    for k in range(1, steps + 1):
        p = direction * step_m * k
        c0 = time.process_time()
        t0 = time.perf_counter()
        r = warm(x0=prev["x"], lam_x0=prev["lam_x"], lam_g0=prev["lam_g"], p=p, **base)
        times.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
        st = warm.stats()
        ipw.append(1e3 * st["t_wall_total"])
        its.append(int(st["iter_count"]))
        statuses[st["return_status"]] = statuses.get(st["return_status"], 0) + 1
        objs.append(float(r["f"]))
        cr = clearance_report(ocp, tr, np.array(r["x"]).ravel(), p)
        hmins.append(cr["min_clearance_checks"] if cr["min_clearance_checks"] is not None else cr["min_clearance_nodes"])
        if st["success"]:
            prev = r
    # consistency: a cold solve of the last step's problem reaches the same objective
    rc = cold(x0=tr["x0"], p=p, **base)
    out["last_step_cold_check"] = {"status": cold.stats()["return_status"], "objective": float(rc["f"]),
                                   "warm_objective": float(r["f"])}
    ts = np.array(times)
    out["warm"] = {
        "solve_ms": {"median": float(np.median(ts)), "p99": float(np.percentile(ts, 99)),
                     "max": float(ts.max()), "min": float(ts.min()), "mean": float(ts.mean())},
        "ipopt_t_wall_total_ms": {"median": float(np.median(ipw)), "p99": float(np.percentile(ipw, 99)),
                                  "max": float(np.max(ipw))},
        "solve_cpu_ms": {"median": float(np.median(cpu)), "p99": float(np.percentile(cpu, 99)),
                         "max": float(np.max(cpu))},
        "iterations": {"median": float(np.median(its)), "max": int(max(its)), "min": int(min(its))},
        "statuses": statuses,
        "objective_first_last": [objs[0], objs[-1]],
        "min_clearance_checks_over_steps": float(min(hmins)),
    }
    if verbose:
        w = out["warm"]
        print(f"  RHC {variant} warm x{steps}: median {w['solve_ms']['median']:.2f} ms, p99 "
              f"{w['solve_ms']['p99']:.2f} ms, max {w['solve_ms']['max']:.2f} ms, iterations median "
              f"{w['iterations']['median']} max {w['iterations']['max']}, statuses {statuses}", flush=True)
    return out


# ----------------------------------------------------------------------------
# Environment and report
# ----------------------------------------------------------------------------

def environment():
    env = {"date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
           "python": platform.python_version(), "casadi": ca.__version__, "numpy": np.__version__}
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        for line in lscpu.splitlines():
            if line.startswith("Model name:"):
                env["cpu"] = line.split(":", 1)[1].strip()
            if line.startswith("CPU(s):"):
                env["cpus"] = line.split(":", 1)[1].strip()
    except OSError:
        pass
    # IPOPT version from its banner (in a child process: the banner goes to C stdout)
    code = ("import casadi as ca; x=ca.SX.sym('x'); "
            "s=ca.nlpsol('s','ipopt',{'x':x,'f':x**2},{'ipopt.print_level':5}); s(x0=1)")
    try:
        txt = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60).stdout
        for line in txt.splitlines():
            if "Ipopt version" in line:
                env["ipopt"] = line.split("Ipopt version")[1].split(",")[0].strip()
            if "Linear solver" in line or "linear solver" in line.lower() and "mumps" in line.lower():
                env.setdefault("ipopt_linear_solver_line", line.strip())
    except (OSError, subprocess.TimeoutExpired):
        pass
    env["threads_env"] = {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")}
    return env


def markdown_table(records):
    head = ("| scenario | method | dynamics | N | status | objective | iter | solve ms median (min-max) | "
            "IPOPT t_wall ms | CPU ms | vars/cons | min h nodes | min h checks | min h dense |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    rows = []
    for r in records:
        s = r["solve_ms"]
        rows.append(f"| {r['scenario']} | {r['method']} | {r['dynamics']} | {r['nodes']} | {r['status']} | "
                    f"{r['objective']:.4f} | {r['iterations']} | {s['median']:.1f} ({s['min']:.1f}-{s['max']:.1f}) | "
                    f"{r['ipopt_t_wall_total_ms']['median']:.1f} | {r['solve_cpu_ms']['median']:.1f} | "
                    f"{r['num_vars']}/{r['num_cons']} | "
                    f"{f3(r['min_clearance_nodes'])} | {f3(r['min_clearance_checks'])} | "
                    f"{f3(r['min_clearance_dense'])} |")
    return head + "\n".join(rows) + "\n"


def rhc_table(rhcs):
    head = ("| RHC variant | dynamics | start h | cold status | cold iter | cold ms | warm solves | warm median ms | "
            "warm p99 ms | warm max ms | warm CPU median ms | warm iter median (max) | warm statuses | min h checks |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    rows = []
    for r in rhcs:
        w, c = r["warm"], r["cold"]
        rows.append(f"| {r['variant']}{' +tuned warm options' if r.get('tuned') else ''} | {r['dynamics']} | "
                    f"{r['start_clearance']:.3f} | {c['status']} | {c['iterations']} | {c['solve_ms']:.1f} | "
                    f"{r['steps']} | {w['solve_ms']['median']:.2f} | "
                    f"{w['solve_ms']['p99']:.2f} | {w['solve_ms']['max']:.2f} | {w['solve_cpu_ms']['median']:.2f} | "
                    f"{w['iterations']['median']:.0f} "
                    f"({w['iterations']['max']}) | {w['statuses']} | {w['min_clearance_checks_over_steps']:.3f} |")
    return head + "\n".join(rows) + "\n"


TUNED_WARM = {"ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6,
              "ipopt.warm_start_slack_bound_push": 1e-6, "ipopt.mu_init": 1e-4}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", nargs="*", help="scenario TOML files")
    ap.add_argument("--all", action="store_true", help="S1-S6 x {trapezoidal, hermite-simpson} + RHC step")
    ap.add_argument("--method", choices=METHODS + ("both",), default="both")
    ap.add_argument("--nodes", type=int, default=None, help="override the file's N")
    ap.add_argument("--dynamics", choices=("explicit", "implicit", "both"), default="both",
                    help="explicit: q̈ = M⁻¹(τ − Cq̇ − g) inside the defects; implicit: q̈ variables and "
                         "inverse-dynamics rows M q̈ + C q̇ + g − τ = 0 (horizon's form); both (default)")
    ap.add_argument("--jit", action="store_true", help="compile the NLP functions to C (gcc -O1); slow to build")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--checks", type=int, default=3,
                    help="clearance check points per interval between the nodes, evenly spaced "
                         "(default 3: 0.25, 0.5, 0.75; 0: at the nodes only, horizon's --clearance nodes)"),
    ap.add_argument("--drop-passive", action="store_true",
                    help="drop clearance rows of links that cannot reach the obstacle (default: keep all)")
    ap.add_argument("--trap-interp", choices=("quadratic", "linear", "cubic"), default="quadratic",
                    help="trapezoidal check-point interpolant (default: Betts' quadratic)")
    ap.add_argument("--rhc-steps", type=int, default=100)
    ap.add_argument("--no-rhc", action="store_true")
    ap.add_argument("--rhc-only", action="store_true")
    ap.add_argument("--selftest", action="store_true")
    ap.add_argument("--out", default=None, help="write JSON results here")
    args = ap.parse_args()

    global DROP_PASSIVE, TRAP_INTERP, JIT, CHECK_S
    DROP_PASSIVE, TRAP_INTERP, JIT = args.drop_passive, args.trap_interp, args.jit
    if args.checks < 0:
        ap.error(f"--checks {args.checks}: expected a count >= 0")
    CHECK_S = tuple((j + 1) / (args.checks + 1) for j in range(args.checks))
    dyns = ("implicit", "explicit") if args.dynamics == "both" else (args.dynamics,)
    st = selftest(verbose=args.selftest or args.all)
    if args.selftest:
        return 0 if st["ok"] else 1
    if not st["ok"]:
        print("model selftest failed", file=sys.stderr)
        return 1
    files = SCENARIOS if args.all else [os.path.abspath(f) for f in args.scenario]
    methods = METHODS if args.method == "both" else (args.method,)
    records = []
    if not args.rhc_only:
        for d in dyns:
            for f in files:
                for m in methods:
                    records.append(solve_case(f, m, runs=args.runs, dynamics=d, nodes=args.nodes))
    rhcs = []
    if (args.all or args.rhc_only) and not args.no_rhc:
        for d in dyns:
            # the brief's literal shape: infeasible from the start state (documented, few steps)
            rhcs.append(rhc_baseline("static-t0.6", steps=min(10, args.rhc_steps), dynamics=d))
            rhcs.append(rhc_baseline("predicted", steps=args.rhc_steps, dynamics=d))
            tuned = rhc_baseline("predicted", steps=args.rhc_steps, warm_extra=TUNED_WARM, dynamics=d)
            tuned["tuned"] = True
            rhcs.append(tuned)
    env = environment()
    if records:
        print()
        print(markdown_table(records))
    if rhcs:
        print(rhc_table(rhcs))
    print(f"date {env['date']}; CPU {env.get('cpu')} ({env.get('cpus')} CPUs); casadi {env['casadi']}; "
          f"IPOPT {env.get('ipopt')}; python {env['python']}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"environment": env, "selftest": st, "check_points_per_interval": list(CHECK_S),
                       "dense_samples_per_interval": DENSE, "cases": records, "rhc": rhcs}, f, indent=1)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
