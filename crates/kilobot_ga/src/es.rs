//! A (mu/mu_I, lambda)-ES with self-adapted step size (Beyer and Schwefel,
//! "Evolution strategies: a comprehensive introduction", 2002), as ask/tell
//! over genes in `[0, 1]`.
//!
//! Each generation draws lambda offspring around the parents' centroid:
//! offspring k mutates the step size first, `s_k = sigma exp(tau N(0,1))`
//! with `tau = 1 / sqrt(2 n)`, then its genes, `x_k = m + s_k N(0, I)`,
//! clamped into `[0, 1]`. [`Es::tell`] keeps the mu = lambda / 4 fittest
//! (comma selection: no parent survives), and the next centroid and step
//! size are their means, so a step size that produced good offspring is
//! inherited. Higher fitness is better, NaN is worst; the seeded stream is
//! the only randomness.

use crate::{GaError, Genome, INITIAL_SIGMA};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

/// The strategy's state: centroid, step size, offspring and RNG.
#[derive(Clone, Debug)]
pub struct Es {
    mu: usize,
    tau: f64,
    mean: Vec<f64>,
    sigma: f64,
    candidates: Vec<Genome>,
    step_sizes: Vec<f64>,
    rng: Pcg64,
}

impl Es {
    /// lambda = `population` offspring of `genome_len` genes around the
    /// centre of the box, step size [`INITIAL_SIGMA`], mu = lambda / 4 (at
    /// least 1).
    pub fn new(population: usize, genome_len: usize, seed: u64) -> Result<Es, GaError> {
        if population < 2 {
            return Err(GaError::Population(population));
        }
        if genome_len < 1 {
            return Err(GaError::GenomeLen(genome_len));
        }
        let mut es = Es {
            mu: (population / 4).max(1),
            tau: 1.0 / (2.0 * genome_len as f64).sqrt(),
            mean: vec![0.5; genome_len],
            sigma: INITIAL_SIGMA,
            candidates: Vec::with_capacity(population),
            step_sizes: Vec::with_capacity(population),
            rng: Pcg64::seed_from_u64(seed),
        };
        es.sample(population);
        Ok(es)
    }

    fn sample(&mut self, lambda: usize) {
        self.candidates.clear();
        self.step_sizes.clear();
        for _ in 0..lambda {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            let s = (self.sigma * (self.tau * z).exp()).clamp(1e-12, 1.0);
            let genes = self
                .mean
                .iter()
                .map(|m| {
                    let z: f64 = StandardNormal.sample(&mut self.rng);
                    (m + s * z).clamp(0.0, 1.0)
                })
                .collect();
            self.candidates.push(genes);
            self.step_sizes.push(s);
        }
    }

    /// The offspring to evaluate now, every gene in `[0, 1]`.
    pub fn ask(&self) -> &[Genome] {
        &self.candidates
    }

    /// The current step size (for tests and reports).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The current centroid, every gene in `[0, 1]`.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Takes one fitness per offspring of [`Es::ask`] (higher is better, NaN
    /// worst), recombines the mu fittest into the next centroid and step
    /// size, and draws the next offspring.
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), GaError> {
        let lambda = self.candidates.len();
        if fitness.len() != lambda {
            return Err(GaError::FitnessCount { expected: lambda, got: fitness.len() });
        }
        let order = crate::best_first(fitness);
        let parents = &order[..self.mu];
        let mu = self.mu as f64;
        for (gene, m) in self.mean.iter_mut().enumerate() {
            *m = parents.iter().map(|&i| self.candidates[i][gene]).sum::<f64>() / mu;
        }
        self.sigma = parents.iter().map(|&i| self.step_sizes[i]).sum::<f64>() / mu;
        self.sample(lambda);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::strategy_tests::{is_deterministic, solves_a_sphere};

    #[test]
    fn finds_the_optimum_of_a_sphere_inside_the_box() {
        solves_a_sphere::<Es>(300, 1e-2);
    }

    #[test]
    fn same_seed_and_fitness_give_the_same_offspring() {
        is_deterministic::<Es>();
    }

    #[test]
    fn a_nan_fitness_is_the_worst() {
        // Candidate 1 is best, the rest tie; NaN at 0 must lose the tie that
        // index order would otherwise win, so mu = 2 picks candidates 1 and 2.
        let mut es = Es::new(8, 2, 1).unwrap();
        let expected: Vec<f64> = (0..2).map(|g| (es.ask()[1][g] + es.ask()[2][g]) / 2.0).collect();
        let mut f = vec![0.0; 8];
        f[0] = f64::NAN;
        f[1] = 1.0;
        es.tell(&f).unwrap();
        assert_eq!(es.mean(), &expected[..]);
    }
}
