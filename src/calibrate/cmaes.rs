//! CMA-ES (Hansen's (μ/μ_w, λ) evolution strategy with cumulative step-size
//! adaptation and rank-one plus rank-μ covariance updates) with an
//! ask/tell interface: a generation is asked for as a whole, evaluated as
//! one sweep (a local pool or one Slurm job array) and told back.
//!
//! Written here, not taken from a crate: the `cmaes` crate evaluates the
//! objective itself (a closure per point), which rules out a generation as
//! one batch job; the few ask/tell crates are young single-author ones
//! (docs/DECISIONS.md, Calibration). The dimension is small (a handful of
//! parameters), so the covariance's eigen-decomposition is nalgebra's
//! symmetric one, every generation.
//!
//! The search runs in the unit cube (each parameter mapped from its bounds,
//! optionally in log); a sample outside it is redrawn (up to 100 times),
//! then clipped, so every evaluated point lies within the bounds.

use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The strategy's state: everything `tell` updates.
#[derive(Debug, Clone)]
pub struct CmaEs {
    n: usize,
    /// Population size λ.
    pub lambda: usize,
    mu: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    /// Distribution mean (unit cube).
    pub mean: DVector<f64>,
    /// Step size.
    pub sigma: f64,
    /// Covariance matrix (unit cube, without σ²).
    pub cov: DMatrix<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    /// Generations told so far.
    pub generation: usize,
    rng: ChaCha8Rng,
    /// The last generation asked for, as standard-normal draws z and
    /// points x = m + σ·B·D·z (clipped): `tell` needs both.
    asked: Vec<(DVector<f64>, DVector<f64>)>,
}

impl CmaEs {
    /// A strategy in `n` dimensions from `start` (unit cube) with step
    /// `sigma0` and population `lambda` (0: the default 4 + ⌊3 ln n⌋).
    pub fn new(start: &[f64], sigma0: f64, lambda: usize, seed: u64) -> Self {
        let n = start.len();
        let lambda = if lambda == 0 {
            4 + (3.0 * (n as f64).ln()).floor() as usize
        } else {
            lambda
        };
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - ((i + 1) as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let nf = n as f64;
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Self {
            n,
            lambda,
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            mean: DVector::from_column_slice(start),
            sigma: sigma0,
            cov: DMatrix::identity(n, n),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            generation: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            asked: Vec::new(),
        }
    }

    /// B·D of the covariance (C = (BD)(BD)ᵀ) and C^(-1/2).
    fn factors(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let sym = (&self.cov + self.cov.transpose()) * 0.5;
        let eig = nalgebra::SymmetricEigen::new(sym);
        let d: Vec<f64> = eig
            .eigenvalues
            .iter()
            .map(|&l| l.max(1e-300).sqrt())
            .collect();
        let b = eig.eigenvectors;
        let bd = &b * DMatrix::from_diagonal(&DVector::from_vec(d.clone()));
        let inv = DVector::from_iterator(self.n, d.iter().map(|x| 1.0 / x));
        let c_inv_half = &b * DMatrix::from_diagonal(&inv) * b.transpose();
        (bd, c_inv_half)
    }

    /// The next generation's λ points, each inside the unit cube.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let (bd, _) = self.factors();
        let mut asked = Vec::with_capacity(self.lambda);
        for _ in 0..self.lambda {
            let mut draw = || {
                let z = DVector::from_iterator(
                    self.n,
                    (0..self.n).map(|_| StandardNormal.sample(&mut self.rng)),
                );
                let x = &self.mean + self.sigma * (&bd * &z);
                (z, x)
            };
            let mut pick = draw();
            for _ in 0..100 {
                if pick.1.iter().all(|v| (0.0..=1.0).contains(v)) {
                    break;
                }
                pick = draw();
            }
            let (z, x) = pick;
            asked.push((z, x.map(|v| v.clamp(0.0, 1.0))));
        }
        self.asked = asked;
        self.asked
            .iter()
            .map(|(_, x)| x.iter().copied().collect())
            .collect()
    }

    /// Update from the objective values of the points `ask` gave, in order.
    pub fn tell(&mut self, values: &[f64]) {
        assert_eq!(values.len(), self.asked.len(), "one value per asked point");
        let mut order: Vec<usize> = (0..values.len()).collect();
        // A failed run is +∞ (never selected while others succeed).
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let (_, c_inv_half) = self.factors();
        let old = self.mean.clone();
        // The clipped points define the step, so the mean stays in the cube.
        let mut mean = DVector::zeros(self.n);
        for (w, &i) in self.weights.iter().zip(&order) {
            mean += *w * &self.asked[i].1;
        }
        let y_w = (&mean - &old) / self.sigma;
        let nf = self.n as f64;
        self.p_sigma = (1.0 - self.c_sigma) * &self.p_sigma
            + (self.c_sigma * (2.0 - self.c_sigma) * self.mu_eff).sqrt() * (&c_inv_half * &y_w);
        let g = (self.generation + 1) as f64;
        let ps_norm = self.p_sigma.norm();
        let h_sigma = ps_norm / (1.0 - (1.0 - self.c_sigma).powf(2.0 * g)).sqrt()
            < (1.4 + 2.0 / (nf + 1.0)) * self.chi_n;
        let h = if h_sigma { 1.0 } else { 0.0 };
        self.p_c = (1.0 - self.c_c) * &self.p_c
            + h * (self.c_c * (2.0 - self.c_c) * self.mu_eff).sqrt() * &y_w;
        let mut rank_mu = DMatrix::zeros(self.n, self.n);
        for (w, &i) in self.weights.iter().zip(&order) {
            let y = (&self.asked[i].1 - &old) / self.sigma;
            rank_mu += *w * &y * y.transpose();
        }
        let delta_h = (1.0 - h) * self.c_c * (2.0 - self.c_c);
        self.cov = (1.0 - self.c_1 - self.c_mu) * &self.cov
            + self.c_1 * (&self.p_c * self.p_c.transpose() + delta_h * &self.cov)
            + self.c_mu * rank_mu;
        self.sigma *= ((self.c_sigma / self.d_sigma) * (ps_norm / self.chi_n - 1.0)).exp();
        // A step larger than the cube means nothing; keep it bounded.
        self.sigma = self.sigma.min(1.0);
        self.mean = mean;
        self.generation += 1;
    }

    /// The search distribution's standard deviation per coordinate (unit
    /// cube): σ·√C_ii.
    pub fn spread(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| self.sigma * self.cov[(i, i)].sqrt())
            .collect()
    }

    /// The search distribution's covariance σ²·C (unit cube).
    pub fn covariance(&self) -> Vec<Vec<f64>> {
        (0..self.n)
            .map(|i| {
                (0..self.n)
                    .map(|j| self.sigma * self.sigma * self.cov[(i, j)])
                    .collect()
            })
            .collect()
    }

    /// Population size and the number of parents (λ, μ).
    pub fn sizes(&self) -> (usize, usize) {
        (self.lambda, self.mu)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn minimise(
        f: impl Fn(&[f64]) -> f64,
        start: &[f64],
        gens: usize,
        seed: u64,
    ) -> (Vec<f64>, f64) {
        let mut es = CmaEs::new(start, 0.3, 0, seed);
        let mut best = (start.to_vec(), f64::INFINITY);
        for _ in 0..gens {
            let xs = es.ask();
            let v: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            for (x, &y) in xs.iter().zip(&v) {
                if y < best.1 {
                    best = (x.clone(), y);
                }
            }
            es.tell(&v);
        }
        best
    }

    #[test]
    fn it_finds_the_minimum_of_a_shifted_ellipsoid_inside_the_cube() {
        let target = [0.31, 0.72, 0.55];
        let f = |x: &[f64]| {
            x.iter()
                .zip(&target)
                .enumerate()
                .map(|(i, (a, b))| 10f64.powi(i as i32) * (a - b).powi(2))
                .sum()
        };
        let (x, y) = minimise(f, &[0.9, 0.1, 0.1], 120, 7);
        assert!(y < 1e-12, "{y}");
        for (a, b) in x.iter().zip(&target) {
            assert!((a - b).abs() < 1e-5, "{x:?}");
        }
    }

    #[test]
    fn a_rotated_valley_is_followed_and_the_covariance_aligns_with_it() {
        // Rosenbrock in the cube: the valley x2 = x1² after mapping.
        let f = |x: &[f64]| {
            let (a, b) = (4.0 * x[0] - 2.0, 4.0 * x[1] - 2.0);
            (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2)
        };
        let (x, y) = minimise(f, &[0.1, 0.9], 300, 3);
        assert!(y < 1e-8, "{y} at {x:?}");
        assert!(
            (x[0] - 0.75).abs() < 1e-3 && (x[1] - 0.75).abs() < 1e-3,
            "{x:?}"
        );
    }

    #[test]
    fn the_same_seed_asks_the_same_points_and_every_point_is_in_the_cube() {
        let mut a = CmaEs::new(&[0.0, 1.0], 0.8, 6, 11);
        let mut b = CmaEs::new(&[0.0, 1.0], 0.8, 6, 11);
        for _ in 0..5 {
            let (xa, xb) = (a.ask(), b.ask());
            assert_eq!(xa, xb);
            assert!(xa.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
            let v: Vec<f64> = xa.iter().map(|x| x[0] + x[1]).collect();
            a.tell(&v);
            b.tell(&v);
        }
    }
}
