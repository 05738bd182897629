//! Unit tests of the KKT system and its two LDLᵀ backends.

use faer::sparse::linalg::cholesky::SymbolicCholeskyRaw;

use super::pattern::inverse_permutation;
use super::*;

/// K = [[h, 0, 1], [0, h, 1], [1, 1, 0]] (n = 2, m = 1).
fn small(h: f64) -> Kkt {
    let hess = [(0, 0), (1, 1)];
    let jac = [(0, 0), (0, 1)];
    let mut k = Kkt::new(2, 1, &hess, &jac, None).unwrap();
    k.assemble(Some(&[h, h]), &[1.0, 1.0], &[0.0, 0.0], &[0.0]);
    k
}

#[test]
fn precomputed_ldlt_matches_faer() {
    // A banded, indefinite KKT-like system with some coupling.
    let n = 30;
    let m = 12;
    let mut hess = Vec::new();
    let mut hv = Vec::new();
    for i in 0..n {
        hess.push((i, i));
        hv.push(2.0 + (i as f64 * 0.7).sin());
        if i + 3 < n {
            hess.push((i + 3, i));
            hv.push(0.3 * (i as f64).cos());
        }
    }
    let mut jac = Vec::new();
    let mut jv = Vec::new();
    for r in 0..m {
        for c in [r, 2 * r + 1, (5 * r + 2) % n] {
            jac.push((r, c));
            jv.push(1.0 + 0.1 * (r + c) as f64);
        }
    }
    jac.sort_unstable();
    jac.dedup();
    jv.truncate(jac.len());
    let mut k = Kkt::new(n, m, &hess, &jac, None).unwrap();
    assert!(matches!(k.backend, Backend::UpLooking(_)));
    k.assemble(Some(&hv), &jv, &vec![0.1; n], &vec![-1e-3; m]);
    assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
    let fast_l = k.l_values.clone();
    let mut b: Vec<f64> = (0..n + m).map(|i| (i as f64).sin()).collect();
    let mut b2 = b.clone();
    k.solve(&mut b, 0);
    // faer's simplicial symbolic factorisation for the same ordering has
    // our L pattern.
    let Backend::UpLooking(f) = &k.backend else { panic!("not the up-looking backend") };
    let inv = inverse_permutation(&f.fwd, n + m).unwrap();
    let sym = SymbolicSparseColMatRef::new_checked(n + m, n + m, &k.col_ptr, None, &k.row_idx);
    let faer = FaerLdl::new(sym, &f.fwd, &inv).unwrap();
    match faer.symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            assert_eq!(s.col_ptr(), &f.l_col_ptr[..]);
            assert_eq!(s.row_idx(), &f.l_row[..]);
        }
        SymbolicCholeskyRaw::Supernodal(_) => panic!("faer chose supernodal"),
    }
    let up_looking = std::mem::replace(&mut k.backend, Backend::Faer(faer));
    assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
    for (a, r) in fast_l.iter().zip(&k.l_values) {
        assert_eq!(a.to_bits(), r.to_bits(), "{a} vs {r}");
    }
    k.solve(&mut b2, 0);
    for (a, r) in b.iter().zip(&b2) {
        assert!((a - r).abs() <= 1e-10 * (1.0 + r.abs()));
    }
    // The up-looking triangular solves do faer's operations in faer's order.
    let mut r_faer: Vec<f64> = (0..n + m).map(|i| (i as f64 * 1.3).cos() * 10.0).collect();
    let mut r_fast = r_faer.clone();
    k.raw_solve(&mut r_faer);
    k.backend = up_looking;
    k.raw_solve(&mut r_fast);
    for (a, r) in r_fast.iter().zip(&r_faer) {
        assert_eq!(a.to_bits(), r.to_bits(), "{a} vs {r}");
    }
    // Wrong inertia is still detected.
    k.assemble(Some(&hv.iter().map(|v| -v).collect::<Vec<_>>()), &jv, &vec![0.0; n], &vec![-1e-3; m]);
    assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Wrong);
}

#[test]
fn inertia_and_solve() {
    let mut k = small(2.0);
    assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
    // Exact solution of K v = b for b = (1, 3, 1): v = (0, 1, 1).
    let mut b = [1.0, 3.0, 1.0];
    k.solve(&mut b, 5);
    let want = [0.0, 1.0, 1.0];
    for i in 0..3 {
        assert!((b[i] - want[i]).abs() < 1e-9, "{b:?}");
    }
}

#[test]
fn wrong_inertia_detected_and_fixed_by_delta_w() {
    // Reduced Hessian on the null space of J = [1 1] is h < 0.
    let mut k = small(-1.0);
    assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Wrong);
    assert_eq!(k.factorize(2.0, 1e-8, 1e-8), Inertia::Correct);
}

/// A dense factor goes to faer's supernodal factorisation (faer's rule):
/// the same inertia and a solve to the same accuracy.
#[test]
fn dense_factor_uses_faer_supernodal() {
    let (n, m) = (150, 10);
    let mut hess = Vec::new();
    let mut hv = Vec::new();
    for c in 0..n {
        for r in c..n {
            hess.push((r, c));
            hv.push(if r == c { n as f64 } else { 0.5 / (1.0 + (r - c) as f64) });
        }
    }
    let mut jac = Vec::new();
    let mut jv = Vec::new();
    for r in 0..m {
        for c in 0..n {
            jac.push((r, c));
            jv.push(((r * n + c) as f64 * 0.37).sin());
        }
    }
    let mut k = Kkt::new(n, m, &hess, &jac, None).unwrap();
    assert!(matches!(k.backend, Backend::Faer(_)), "a dense factor is faer's");
    assert_eq!(k.ordering().map(|o| o.len()), Some(n + m));
    k.assemble(Some(&hv), &jv, &vec![0.0; n], &vec![-1e-3; m]);
    assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
    let b: Vec<f64> = (0..n + m).map(|i| (i as f64 * 0.7).cos()).collect();
    let mut v = b.clone();
    let rel = k.solve(&mut v, 2);
    assert!(rel <= 1e-10, "relative residual {rel}");
}

#[test]
fn zero_shift_failure_is_predicted_exactly() {
    // Zero Hessian: some variable is eliminated first with a zero pivot.
    let mut k = small(0.0);
    assert!(!k.leaf_vars.is_empty());
    assert!(k.zero_shift_fails());
    assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Singular);
    // A bound term on both variables: no zero pivot, no prediction.
    k.assemble(Some(&[0.0, 0.0]), &[1.0, 1.0], &[0.5, 0.5], &[0.0]);
    assert!(!k.zero_shift_fails());
    assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
    // Nonzero Hessian: no prediction either.
    let mut k = small(2.0);
    assert!(!k.zero_shift_fails());
    assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
}

#[test]
fn structurally_zero_diagonal_is_fine() {
    // Zero Hessian: the pattern still has the diagonal; a positive δw
    // makes the matrix quasi-definite.
    let mut k = small(0.0);
    assert_eq!(k.factorize(1e-4, 1e-8, 1e-8), Inertia::Correct);
}
