//! CMA-ES (Hansen's (mu/mu_w, lambda)-CMA-ES, as in "The CMA Evolution
//! Strategy: A Tutorial", 2016) as ask/tell, over genes in `[0, 1]`.
//!
//! Each generation samples lambda candidates `x = m + sigma B D z` with
//! `z ~ N(0, I)`; what [`Cmaes::ask`] hands out is each candidate clamped
//! into `[0, 1]` (a LUT's motor speeds), and [`Cmaes::tell`] learns from
//! those clamped candidates (repair by projection), so the mean, the step
//! size and the covariance never chase a point that was not evaluated.
//! The mean is kept inside the box too. Higher fitness is better, NaN is
//! worst; the only randomness is the seeded stream, so the same seed and
//! fitness values give the same candidates bit for bit.

use crate::{GaError, Genome};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

/// The strategy's state: distribution, evolution paths, candidates, RNG.
#[derive(Clone, Debug)]
pub struct Cmaes {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    cov: DMatrix<f64>,
    /// Eigenvectors (columns) and the square roots of the eigenvalues of `cov`.
    basis: DMatrix<f64>,
    scales: DVector<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    candidates: Vec<Genome>,
    generation: usize,
    rng: Pcg64,
}

/// The initial step size: a third of the gene range, about the spread of
/// the GA's uniform first population (its standard deviation is 0.29).
pub const INITIAL_SIGMA: f64 = 0.3;

impl Cmaes {
    /// lambda = `population` candidates of `genome_len` genes, the mean at
    /// the centre of the box, step size [`INITIAL_SIGMA`], default weights
    /// and learning rates of the tutorial (mu = lambda / 2).
    pub fn new(population: usize, genome_len: usize, seed: u64) -> Result<Cmaes, GaError> {
        if population < 2 {
            return Err(GaError::Population(population));
        }
        if genome_len < 1 {
            return Err(GaError::GenomeLen(genome_len));
        }
        let (n, lambda) = (genome_len, population);
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu).map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln()).collect();
        let total: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / total).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu = (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let mut es = Cmaes {
            n,
            lambda,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            mean: DVector::from_element(n, 0.5),
            sigma: INITIAL_SIGMA,
            cov: DMatrix::identity(n, n),
            basis: DMatrix::identity(n, n),
            scales: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            candidates: Vec::with_capacity(lambda),
            generation: 0,
            rng: Pcg64::seed_from_u64(seed),
        };
        es.sample();
        Ok(es)
    }

    fn sample(&mut self) {
        self.candidates.clear();
        for _ in 0..self.lambda {
            let z = DVector::from_fn(self.n, |_, _| StandardNormal.sample(&mut self.rng));
            let x = &self.mean + self.sigma * (&self.basis * self.scales.component_mul(&z));
            self.candidates.push(x.iter().map(|v| v.clamp(0.0, 1.0)).collect());
        }
    }

    /// The candidates to evaluate now, every gene in `[0, 1]`.
    pub fn ask(&self) -> &[Genome] {
        &self.candidates
    }

    /// How many times [`Cmaes::tell`] has updated the distribution.
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// The current step size (for tests and reports).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The current mean, every gene in `[0, 1]`.
    pub fn mean(&self) -> &[f64] {
        self.mean.as_slice()
    }

    /// Takes one fitness per candidate of [`Cmaes::ask`] (higher is better,
    /// NaN worst), updates mean, paths, covariance and step size, and
    /// samples the next candidates.
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), GaError> {
        if fitness.len() != self.lambda {
            return Err(GaError::FitnessCount { expected: self.lambda, got: fitness.len() });
        }
        let order = crate::best_first(fitness);
        let steps: Vec<DVector<f64>> = order
            .iter()
            .take(self.weights.len())
            .map(|&i| (DVector::from_column_slice(&self.candidates[i]) - &self.mean) / self.sigma)
            .collect();
        let mut step = DVector::zeros(self.n);
        for (w, y) in self.weights.iter().zip(&steps) {
            step += *w * y;
        }
        self.mean += self.sigma * &step;
        self.mean.apply(|v| *v = v.clamp(0.0, 1.0));

        // C^(-1/2) step = B D^-1 B^T step.
        let whitened = &self.basis * (self.basis.transpose() * &step).component_div(&self.scales);
        let cs = self.c_sigma;
        self.p_sigma = (1.0 - cs) * &self.p_sigma + (cs * (2.0 - cs) * self.mu_eff).sqrt() * whitened;
        let norm = self.p_sigma.norm();
        let decay = 1.0 - (1.0 - cs).powi(2 * (self.generation as i32 + 1));
        let nf = self.n as f64;
        let h_sigma = norm / decay.sqrt() < (1.4 + 2.0 / (nf + 1.0)) * self.chi_n;
        let cc = self.c_c;
        let h = if h_sigma { 1.0 } else { 0.0 };
        self.p_c = (1.0 - cc) * &self.p_c + h * (cc * (2.0 - cc) * self.mu_eff).sqrt() * &step;

        let mut rank_mu = DMatrix::zeros(self.n, self.n);
        for (w, y) in self.weights.iter().zip(&steps) {
            rank_mu += *w * y * y.transpose();
        }
        let rank_one = &self.p_c * self.p_c.transpose() + (1.0 - h) * cc * (2.0 - cc) * &self.cov;
        self.cov = (1.0 - self.c_1 - self.c_mu) * &self.cov + self.c_1 * rank_one + self.c_mu * rank_mu;
        self.cov = 0.5 * (&self.cov + self.cov.transpose());
        self.sigma *= ((cs / self.d_sigma) * (norm / self.chi_n - 1.0)).exp();
        // A step size beyond the box helps nothing; one of 0 would stall.
        self.sigma = self.sigma.clamp(1e-12, 1.0);

        let eigen = SymmetricEigen::new(self.cov.clone());
        self.basis = eigen.eigenvectors;
        self.scales = eigen.eigenvalues.map(|e| e.max(1e-20).sqrt());
        self.generation += 1;
        self.sample();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::strategy_tests::{is_deterministic, solves_a_sphere};

    #[test]
    fn finds_the_optimum_of_a_sphere_inside_the_box() {
        solves_a_sphere::<Cmaes>(150, 1e-3);
    }

    #[test]
    fn same_seed_and_fitness_give_the_same_candidates() {
        is_deterministic::<Cmaes>();
    }

    /// The best mu = lambda / 2 candidates set the new mean: with every
    /// candidate tied but a NaN (worst), the NaN one must not pull it.
    #[test]
    fn a_nan_fitness_is_the_worst() {
        let mut with_nan = Cmaes::new(4, 2, 1).unwrap();
        let mut without = with_nan.clone();
        with_nan.tell(&[f64::NAN, 0.0, 0.0, 0.0]).unwrap();
        without.tell(&[f64::NEG_INFINITY, 0.0, 0.0, 0.0]).unwrap();
        assert_eq!(with_nan.mean(), without.mean());
        let mut first_best = Cmaes::new(4, 2, 1).unwrap();
        first_best.tell(&[0.0, 0.0, 0.0, 0.0]).unwrap();
        assert_ne!(with_nan.mean(), first_best.mean(), "the NaN candidate was ranked first");
    }
}
