//! The generational GA of MODEL.md §7, as ask/tell.
//!
//! [`Ga::ask`] hands out the current population; the caller evaluates it
//! however it likes (in-process, over ROS 2 services, on another machine) and
//! hands the fitness back with [`Ga::tell`], which breeds the next generation.
//! The GA never learns how an evaluation ran. Its only randomness is its own
//! seeded stream, so the same seed and the same fitness values always give
//! the same populations.
//!
//! A NaN fitness counts as the worst possible fitness, never a panic.
//!
//! Beside the GA, two evolution strategies over the same genes keep the same
//! ask/tell shape: [`Cmaes`] and [`Es`]; [`Optimizer`] is whichever of the
//! three a config names ([`OptimizerKind`]).

mod cmaes;
mod es;

pub use cmaes::{Cmaes, INITIAL_SIGMA};
pub use es::Es;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// One individual: a vector of genes in `[0, 1]`.
pub type Genome = Vec<f64>;

/// The GA's parameters (MODEL.md §7; MODEL.md §10 makes every one configurable).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaParams {
    /// Individuals per generation (50: one per robot).
    pub population: usize,
    /// Genes per individual (20 for a 10-row LUT).
    pub genome_len: usize,
    /// Best individuals copied unchanged into the next generation.
    pub elites: usize,
    /// Individuals drawn (distinct) per tournament; the fittest wins.
    pub tournament_size: usize,
    /// Probability that a child is a single-point crossover of its parents
    /// rather than a copy of parent A.
    pub crossover_rate: f64,
    /// Per-gene probability that a child's gene is redrawn uniformly; 0 turns
    /// mutation off (settings without M).
    pub mutation_rate: f64,
}

/// A [`GaParams`] or [`Ga::tell`] argument that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaError {
    #[error("{}", self.describe())]
    Population(usize),
    #[error("{}", self.describe())]
    GenomeLen(usize),
    #[error("{}", self.describe())]
    Elites { elites: usize, population: usize },
    #[error("{}", self.describe())]
    Tournament { got: usize, max: usize },
    #[error("{}", self.describe())]
    Probability { name: &'static str, value: f64 },
    #[error("tell: expected {expected} fitness values (one per individual), got {got}")]
    FitnessCount { expected: usize, got: usize },
    #[error(
        "initial population: expected {expected_n} genomes of {expected_len} genes in [0, 1]; genome {index} is not"
    )]
    BadGenome { index: usize, expected_n: usize, expected_len: usize },
}

impl GaError {
    /// The parameter a [`GaParams::validate`] error is about (`ga.elites`);
    /// None for the errors of a running GA.
    pub fn field(&self) -> Option<String> {
        Some(match self {
            GaError::Population(_) => "ga.population".into(),
            GaError::GenomeLen(_) => "ga.genome_len".into(),
            GaError::Elites { .. } => "ga.elites".into(),
            GaError::Tournament { .. } => "ga.tournament_size".into(),
            GaError::Probability { name, .. } => format!("ga.{name}"),
            GaError::FitnessCount { .. } | GaError::BadGenome { .. } => return None,
        })
    }

    /// What a parameter must be, and what it was, without the field's name.
    pub fn requirement(&self) -> String {
        match self {
            GaError::Population(n) => format!("must be at least 2, got {n}"),
            GaError::GenomeLen(n) => format!("must be at least 2 (a crossover needs a cut), got {n}"),
            GaError::Elites { elites, population } => {
                format!("must be below the population ({population}), got {elites}")
            }
            GaError::Tournament { got, max } => {
                format!("must be in 1..={max} (population - 1, so that parent B can differ from A), got {got}")
            }
            GaError::Probability { value, .. } => format!("must be a probability in [0, 1], got {value}"),
            other => other.to_string(),
        }
    }

    fn describe(&self) -> String {
        format!("{} {}", self.field().unwrap_or_default(), self.requirement())
    }
}

impl GaParams {
    pub fn validate(&self) -> Result<(), GaError> {
        if self.population < 2 {
            return Err(GaError::Population(self.population));
        }
        if self.genome_len < 2 {
            return Err(GaError::GenomeLen(self.genome_len));
        }
        if self.elites >= self.population {
            return Err(GaError::Elites { elites: self.elites, population: self.population });
        }
        if self.tournament_size == 0 || self.tournament_size > self.population - 1 {
            return Err(GaError::Tournament { got: self.tournament_size, max: self.population - 1 });
        }
        for (name, value) in [("crossover_rate", self.crossover_rate), ("mutation_rate", self.mutation_rate)] {
            if !(0.0..=1.0).contains(&value) {
                return Err(GaError::Probability { name, value });
            }
        }
        Ok(())
    }
}

/// The GA's whole state: parameters, current population, generation count, RNG.
#[derive(Clone, Debug)]
pub struct Ga {
    params: GaParams,
    population: Vec<Genome>,
    next: Vec<Genome>,
    generation: usize,
    rng: Pcg64,
}

impl Ga {
    /// A GA whose first population is uniform random genes, drawn from `seed`.
    pub fn new(params: GaParams, seed: u64) -> Result<Ga, GaError> {
        params.validate()?;
        let mut rng = Pcg64::seed_from_u64(seed);
        let population =
            (0..params.population).map(|_| (0..params.genome_len).map(|_| rng.random::<f64>()).collect()).collect();
        Ok(Ga::from_parts(params, population, rng))
    }

    /// A GA that starts from a given population (e.g. a saved one).
    pub fn with_population(params: GaParams, population: Vec<Genome>, seed: u64) -> Result<Ga, GaError> {
        params.validate()?;
        let bad = |g: &Genome| g.len() != params.genome_len || g.iter().any(|x| !(0.0..=1.0).contains(x));
        if population.len() != params.population {
            return Err(GaError::BadGenome {
                index: population.len(),
                expected_n: params.population,
                expected_len: params.genome_len,
            });
        }
        if let Some(index) = population.iter().position(bad) {
            return Err(GaError::BadGenome { index, expected_n: params.population, expected_len: params.genome_len });
        }
        Ok(Ga::from_parts(params, population, Pcg64::seed_from_u64(seed)))
    }

    fn from_parts(params: GaParams, population: Vec<Genome>, rng: Pcg64) -> Ga {
        let next = population.clone();
        Ga { params, population, next, generation: 0, rng }
    }

    /// The population to evaluate now.
    pub fn ask(&self) -> &[Genome] {
        &self.population
    }

    /// How many times [`Ga::tell`] has bred a new generation.
    pub fn generation(&self) -> usize {
        self.generation
    }

    pub fn params(&self) -> &GaParams {
        &self.params
    }

    /// Takes one fitness value per individual of [`Ga::ask`] (higher is
    /// better, NaN is worst) and replaces the population with the next
    /// generation: elites first, then children of tournament winners.
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), GaError> {
        let n = self.params.population;
        if fitness.len() != n {
            return Err(GaError::FitnessCount { expected: n, got: fitness.len() });
        }
        let fitness: Vec<f64> = fitness.iter().map(|&f| if f.is_nan() { f64::NEG_INFINITY } else { f }).collect();

        // Elites: the best individuals by fitness; ties go to the lower index.
        for (slot, &i) in best_first(&fitness).iter().take(self.params.elites).enumerate() {
            self.next[slot].clone_from(&self.population[i]);
        }

        for slot in self.params.elites..n {
            let a = tournament(&fitness, self.params.tournament_size, None, &mut self.rng);
            let b = tournament(&fitness, self.params.tournament_size, Some(a), &mut self.rng);
            let child = &mut self.next[slot];
            if self.rng.random_bool(self.params.crossover_rate) {
                let cut = self.rng.random_range(1..self.params.genome_len);
                single_point_crossover(&self.population[a], &self.population[b], cut, child);
            } else {
                child.clone_from(&self.population[a]);
            }
            mutate(child, self.params.mutation_rate, &mut self.rng);
        }
        std::mem::swap(&mut self.population, &mut self.next);
        self.generation += 1;
        Ok(())
    }
}

/// Which optimiser breeds the genomes (config key `optimizer`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OptimizerKind {
    /// The paper's generational GA (MODEL.md §7).
    #[default]
    Ga,
    /// CMA-ES over the same genes, lambda = the population ([`Cmaes`]).
    Cmaes,
    /// A (mu/mu, lambda)-ES with self-adapted step size, lambda = the
    /// population ([`Es`]).
    Es,
}

impl std::str::FromStr for OptimizerKind {
    type Err = String;

    /// `ga`, `cmaes` or `es`, as a config file spells them.
    fn from_str(s: &str) -> Result<OptimizerKind, String> {
        match s {
            "ga" => Ok(OptimizerKind::Ga),
            "cmaes" => Ok(OptimizerKind::Cmaes),
            "es" => Ok(OptimizerKind::Es),
            _ => Err(format!("'{s}' is none of 'ga', 'cmaes', 'es'")),
        }
    }
}

impl std::fmt::Display for OptimizerKind {
    /// As a config file spells it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            OptimizerKind::Ga => "ga",
            OptimizerKind::Cmaes => "cmaes",
            OptimizerKind::Es => "es",
        })
    }
}

/// One of the ask/tell optimisers; whoever evaluates sees only genomes and
/// hands back one fitness per genome.
#[derive(Clone, Debug)]
pub enum Optimizer {
    Ga(Ga),
    /// Boxed: its matrices make it the largest by far.
    Cmaes(Box<Cmaes>),
    Es(Es),
}

impl Optimizer {
    /// An optimiser of `kind` for `params` (CMA-ES and the ES use only the
    /// population and the genome length), seeded with `seed`.
    pub fn new(kind: OptimizerKind, params: GaParams, seed: u64) -> Result<Optimizer, GaError> {
        Ok(match kind {
            OptimizerKind::Ga => Optimizer::Ga(Ga::new(params, seed)?),
            OptimizerKind::Cmaes => Optimizer::Cmaes(Box::new(Cmaes::new(params.population, params.genome_len, seed)?)),
            OptimizerKind::Es => Optimizer::Es(Es::new(params.population, params.genome_len, seed)?),
        })
    }

    /// The genomes to evaluate now.
    pub fn ask(&self) -> &[Genome] {
        match self {
            Optimizer::Ga(ga) => ga.ask(),
            Optimizer::Cmaes(es) => es.ask(),
            Optimizer::Es(es) => es.ask(),
        }
    }

    /// One fitness per genome of [`Optimizer::ask`]; higher is better, NaN worst.
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), GaError> {
        match self {
            Optimizer::Ga(ga) => ga.tell(fitness),
            Optimizer::Cmaes(es) => es.tell(fitness),
            Optimizer::Es(es) => es.tell(fitness),
        }
    }
}

/// Tests both evolution strategies share: what they must do on a smooth
/// problem inside the box, and determinism.
#[cfg(test)]
pub(crate) mod strategy_tests {
    use crate::{Cmaes, Es, GaError, Genome};

    /// What the tests need of a strategy.
    pub trait Strategy: Sized {
        fn create(population: usize, genome_len: usize, seed: u64) -> Result<Self, GaError>;
        fn candidates(&self) -> &[Genome];
        fn learn(&mut self, fitness: &[f64]) -> Result<(), GaError>;
        fn centre(&self) -> &[f64];
        fn step_size(&self) -> f64;
    }

    macro_rules! strategy {
        ($t:ty) => {
            impl Strategy for $t {
                fn create(population: usize, genome_len: usize, seed: u64) -> Result<Self, GaError> {
                    <$t>::new(population, genome_len, seed)
                }
                fn candidates(&self) -> &[Genome] {
                    self.ask()
                }
                fn learn(&mut self, fitness: &[f64]) -> Result<(), GaError> {
                    self.tell(fitness)
                }
                fn centre(&self) -> &[f64] {
                    self.mean()
                }
                fn step_size(&self) -> f64 {
                    self.sigma()
                }
            }
        };
    }
    strategy!(Cmaes);
    strategy!(Es);

    /// Maximising -|x - target|^2 from the centre of the box (50 candidates,
    /// 20 genes): the mean must end within `tolerance` of a target inside
    /// the box in every gene, the step size below 0.01.
    pub fn solves_a_sphere<S: Strategy>(generations: usize, tolerance: f64) {
        let target: Vec<f64> = (0..20).map(|i| 0.1 + 0.04 * i as f64).collect();
        let mut es = S::create(50, 20, 7).unwrap();
        for _ in 0..generations {
            let fitness: Vec<f64> = es
                .candidates()
                .iter()
                .map(|x| -x.iter().zip(&target).map(|(a, b)| (a - b) * (a - b)).sum::<f64>())
                .collect();
            es.learn(&fitness).unwrap();
        }
        let err = es.centre().iter().zip(&target).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err < tolerance, "mean off by {err}");
        assert!(es.step_size() < 0.01, "step size {}", es.step_size());
    }

    /// The same seed and fitness give the same candidates (a NaN among
    /// them), another seed others; every gene is in [0, 1]; a wrong
    /// fitness count is an error.
    pub fn is_deterministic<S: Strategy>() {
        let run = |seed| {
            let mut es = S::create(12, 4, seed).unwrap();
            for g in 0..5 {
                let f: Vec<f64> = (0..12).map(|i| if i == g { f64::NAN } else { es.candidates()[i][0] }).collect();
                es.learn(&f).unwrap();
            }
            es.candidates().to_vec()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
        assert!(run(5).iter().flatten().all(|g| (0.0..=1.0).contains(g)));
        let mut es = S::create(12, 4, 1).unwrap();
        assert_eq!(es.learn(&[1.0; 11]), Err(GaError::FitnessCount { expected: 12, got: 11 }));
    }
}

/// Indices of `fitness` from the fittest down, NaN counted as the worst
/// value and ties going to the lower index.
pub(crate) fn best_first(fitness: &[f64]) -> Vec<usize> {
    let key = |f: f64| if f.is_nan() { f64::NEG_INFINITY } else { f };
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| key(fitness[b]).total_cmp(&key(fitness[a])).then(a.cmp(&b)));
    order
}

/// Draws `size` distinct individuals (never `exclude`) and returns the
/// fittest; on a tie the one drawn first wins.
pub fn tournament<R: Rng>(fitness: &[f64], size: usize, exclude: Option<usize>, rng: &mut R) -> usize {
    let pool = fitness.len() - usize::from(exclude.is_some());
    let skip = |i: usize| match exclude {
        Some(e) if i >= e => i + 1,
        _ => i,
    };
    let mut best: Option<usize> = None;
    for drawn in rand::seq::index::sample(rng, pool, size).iter() {
        let i = skip(drawn);
        if best.is_none_or(|b| fitness[i] > fitness[b]) {
            best = Some(i);
        }
    }
    best.expect("tournament size is at least 1")
}

/// Writes into `child` the genes of `a` before `cut` and those of `b` from `cut` on.
pub fn single_point_crossover(a: &[f64], b: &[f64], cut: usize, child: &mut Genome) {
    child.clear();
    child.extend_from_slice(&a[..cut]);
    child.extend_from_slice(&b[cut..]);
}

/// Replaces each gene, with probability `rate`, by a fresh uniform value in `[0, 1)`.
pub fn mutate<R: Rng>(genes: &mut [f64], rate: f64, rng: &mut R) {
    if rate <= 0.0 {
        return;
    }
    for g in genes {
        if rng.random_bool(rate) {
            *g = rng.random::<f64>();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> GaParams {
        GaParams {
            population: 10,
            genome_len: 20,
            elites: 1,
            tournament_size: 2,
            crossover_rate: 0.3,
            mutation_rate: 0.02,
        }
    }

    #[test]
    fn crossover_takes_a_before_the_cut_and_b_after() {
        let a: Vec<f64> = (0..20).map(|i| i as f64 / 100.0).collect();
        let b = vec![1.0; 20];
        let mut child = Vec::new();
        single_point_crossover(&a, &b, 5, &mut child);
        assert_eq!(&child[..5], &[0.0, 0.01, 0.02, 0.03, 0.04]);
        assert!(child[5..].iter().all(|&g| g == 1.0));
        assert_eq!(child.len(), 20);
    }

    #[test]
    fn mutation_rate_zero_changes_nothing_and_one_changes_every_gene() {
        let mut rng = Pcg64::seed_from_u64(3);
        let mut g = vec![2.0; 20]; // out of [0, 1] so that any redraw shows
        mutate(&mut g, 0.0, &mut rng);
        assert!(g.iter().all(|&x| x == 2.0));
        mutate(&mut g, 1.0, &mut rng);
        assert!(g.iter().all(|&x| (0.0..1.0).contains(&x)));
    }

    #[test]
    fn tournament_of_everyone_picks_the_best_and_exclusion_is_honoured() {
        let mut rng = Pcg64::seed_from_u64(1);
        let f = [1.0, 5.0, 3.0, f64::NEG_INFINITY];
        for _ in 0..20 {
            assert_eq!(tournament(&f, 4, None, &mut rng), 1);
            assert_eq!(tournament(&f, 3, Some(1), &mut rng), 2);
            assert_ne!(tournament(&f, 1, Some(0), &mut rng), 0);
        }
    }

    #[test]
    fn nan_fitness_is_worst_and_the_elite_survives() {
        let mut ga = Ga::new(params(), 9).unwrap();
        let mut fitness = vec![f64::NAN; 10];
        fitness[6] = 0.5;
        fitness[2] = 0.1;
        let best = ga.ask()[6].clone();
        ga.tell(&fitness).unwrap();
        assert_eq!(ga.ask()[0], best);
        assert_eq!(ga.ask().len(), 10);
        assert_eq!(ga.generation(), 1);
    }

    #[test]
    fn wrong_fitness_count_and_bad_params_are_errors() {
        let mut ga = Ga::new(params(), 1).unwrap();
        assert_eq!(ga.tell(&[1.0; 3]), Err(GaError::FitnessCount { expected: 10, got: 3 }));
        let bad = GaParams { tournament_size: 10, ..params() };
        assert!(matches!(Ga::new(bad, 1), Err(GaError::Tournament { got: 10, max: 9 })));
        let bad = GaParams { crossover_rate: 1.5, ..params() };
        assert!(matches!(Ga::new(bad, 1), Err(GaError::Probability { name: "crossover_rate", .. })));
        let bad = GaParams { elites: 10, ..params() };
        assert!(Ga::new(bad, 1).is_err());
    }

    #[test]
    fn same_seed_same_fitness_same_populations() {
        let run = || {
            let mut ga = Ga::new(params(), 42).unwrap();
            for g in 0..5 {
                let f: Vec<f64> = ga.ask().iter().map(|x| x.iter().sum::<f64>() + g as f64).collect();
                ga.tell(&f).unwrap();
            }
            ga.ask().to_vec()
        };
        assert_eq!(run(), run());
    }
}
