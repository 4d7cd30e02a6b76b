//! The two solvers of the fit: non-negative least squares (Lawson and
//! Hanson 1974, the active-set method), so no fitted modulus or viscosity
//! is ever negative, and Levenberg–Marquardt with a central-difference
//! Jacobian for the few nonlinear parameters around it.

use nalgebra::{DMatrix, DVector};

/// `x ≥ 0` minimising `|A·x − b|` (Lawson–Hanson NNLS).
pub fn nnls(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let n = a.ncols();
    let mut x = DVector::zeros(n);
    let mut passive = vec![false; n];
    let tol = 1e-12 * a.norm().max(f64::MIN_POSITIVE) * b.norm().max(f64::MIN_POSITIVE);
    for _ in 0..(3 * n + 10) {
        let w = a.transpose() * (b - a * &x);
        // The most promising variable still held at zero.
        let Some((j, wj)) = (0..n)
            .filter(|&j| !passive[j])
            .map(|j| (j, w[j]))
            .max_by(|p, q| p.1.total_cmp(&q.1))
        else {
            break;
        };
        if wj <= tol {
            break;
        }
        passive[j] = true;
        loop {
            let z = solve_passive(a, b, &passive);
            if (0..n).all(|i| !passive[i] || z[i] > 0.0) {
                x = z;
                break;
            }
            // Step back to the boundary and drop the variables that hit it.
            let mut alpha = f64::INFINITY;
            for i in 0..n {
                if passive[i] && z[i] <= 0.0 {
                    alpha = alpha.min(x[i] / (x[i] - z[i]));
                }
            }
            for i in 0..n {
                x[i] += alpha * (z[i] - x[i]);
                if passive[i] && x[i] <= 1e-300 {
                    passive[i] = false;
                    x[i] = 0.0;
                }
            }
        }
    }
    x
}

/// The least-squares solution on the passive columns (zero elsewhere).
fn solve_passive(a: &DMatrix<f64>, b: &DVector<f64>, passive: &[bool]) -> DVector<f64> {
    let cols: Vec<usize> = (0..passive.len()).filter(|&i| passive[i]).collect();
    let sub = DMatrix::from_fn(a.nrows(), cols.len(), |r, c| a[(r, cols[c])]);
    let sol = sub
        .clone()
        .svd(true, true)
        .solve(b, 1e-14)
        .unwrap_or_else(|_| DVector::zeros(cols.len()));
    let mut z = DVector::zeros(passive.len());
    for (k, &i) in cols.iter().enumerate() {
        z[i] = sol[k];
    }
    z
}

/// Levenberg–Marquardt on the residuals `f(θ)` from `x0`: the parameters
/// and the final sum of squares.
pub fn levenberg_marquardt(
    f: &impl Fn(&[f64]) -> Vec<f64>,
    x0: &[f64],
    iterations: usize,
) -> (Vec<f64>, f64) {
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut x = x0.to_vec();
    let mut r = f(&x);
    let mut c = cost(&r);
    let mut lambda = 1.0;
    let n = x.len();
    for _ in 0..iterations {
        // Central differences: the residuals are smooth in the parameters.
        let mut jac = DMatrix::zeros(r.len(), n);
        for j in 0..n {
            let h = 1e-6 * x[j].abs().max(1e-3);
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[j] += h;
            xm[j] -= h;
            let (rp, rm) = (f(&xp), f(&xm));
            for i in 0..r.len() {
                jac[(i, j)] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let jt = jac.transpose();
        let jtj = &jt * &jac;
        let g = &jt * DVector::from_column_slice(&r);
        let mut improved = false;
        for _ in 0..30 {
            let mut m = jtj.clone();
            for d in 0..n {
                m[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let Some(step) = m.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let xn: Vec<f64> = x.iter().zip(step.iter()).map(|(a, s)| a + s).collect();
            let rn = f(&xn);
            let cn = cost(&rn);
            if cn.is_finite() && cn < c {
                let rel = (c - cn) / c.max(f64::MIN_POSITIVE);
                x = xn;
                r = rn;
                c = cn;
                lambda = (lambda * 0.3).max(1e-12);
                improved = rel > 1e-15;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (x, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nnls_keeps_coefficients_non_negative_and_solves_feasible_systems() {
        // A feasible system: the exact non-negative solution.
        let a = DMatrix::from_row_slice(
            4,
            3,
            &[1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 2.0, 1.0, 1.0],
        );
        let x_true = DVector::from_column_slice(&[0.5, 2.0, 0.0]);
        let x = nnls(&a, &(&a * &x_true));
        assert!((x - x_true).norm() < 1e-10);
        // An infeasible one: the unconstrained solution has a negative
        // entry; NNLS pins it at 0.
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let b = DVector::from_column_slice(&[1.0, -2.0, 0.0]);
        let x = nnls(&a, &b);
        assert!(x.iter().all(|&v| v >= 0.0));
        assert!((x[1]).abs() < 1e-12 && (x[0] - 0.5).abs() < 1e-10);
    }

    #[test]
    fn levenberg_marquardt_finds_an_exponentials_rate() {
        let ts: Vec<f64> = (0..20).map(|i| i as f64 * 0.2).collect();
        let f = |p: &[f64]| {
            ts.iter()
                .map(|&t| p[0] * (-p[1] * t).exp() - 3.0 * (-0.7 * t).exp())
                .collect()
        };
        let (p, c) = levenberg_marquardt(&f, &[1.0, 0.1], 200);
        assert!(
            (p[0] - 3.0).abs() < 1e-8 && (p[1] - 0.7).abs() < 1e-8 && c < 1e-16,
            "{p:?} {c}"
        );
    }
}
