//! The embedded evolution: the GA of `ga_node` asking, the simulation core
//! evaluating in-process, trials in parallel.

use crate::experiment::ExperimentConfig;
use crate::setting::Setting;
use ga_node::{Ga, GaError, Genome};
use kilobot_controller_node::{LUT_ROWS, Lut, LutController, SituationIndex};
use kilobot_sim_node::{
    ConfigError, EvaluationMetrics, EvaluationOutcome, EvaluationSeed, PlacementError, Simulation, Stream,
    stream_seed,
};
use serde::{Deserialize, Serialize};

/// What can stop an evolution run.
#[derive(Debug, thiserror::Error)]
pub enum EvolveError {
    #[error("{0}")]
    Config(#[from] ConfigError),
    #[error("{0}")]
    Ga(#[from] GaError),
    #[error("{0}")]
    Placement(#[from] PlacementError),
    #[error("genome {index}: {source}")]
    Genome { index: usize, source: kilobot_controller_node::LutError },
}

/// One row of `generations.csv`: one generation of one trial of one setting.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationRecord {
    pub setting: String,
    pub trial: usize,
    pub generation: usize,
    /// Sum of the individual fitnesses.
    pub group_performance: f64,
    pub best_fitness: f64,
    pub mean_fitness: f64,
    /// Mean left motor speed over the population and the 10 rows.
    pub mean_left: f64,
    /// Mean right motor speed over the population and the 10 rows.
    pub mean_right: f64,
    #[serde(flatten)]
    pub metrics: EvaluationMetrics,
}

/// The header of `generations.csv`, in column order.
pub const CSV_HEADER: &str = "setting,trial,generation,group_performance,best_fitness,mean_fitness,mean_left,mean_right,mean_light_distance_m,phototaxis_fraction,clusters,largest_cluster_fraction";

impl GenerationRecord {
    /// The record as a CSV line (no newline). Floats use Rust's shortest
    /// round-trip form, so equal lines mean bit-equal values.
    pub fn csv_line(&self) -> String {
        let m = &self.metrics;
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.setting,
            self.trial,
            self.generation,
            self.group_performance,
            self.best_fitness,
            self.mean_fitness,
            self.mean_left,
            self.mean_right,
            m.mean_light_distance_m,
            m.phototaxis_fraction,
            m.clusters,
            m.largest_cluster_fraction
        )
    }
}

/// Everything one trial produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    pub setting: String,
    pub trial: usize,
    pub trial_seed: u64,
    pub generations: Vec<GenerationRecord>,
    /// The last evaluated population, with the fitness it scored.
    pub final_population: Vec<Individual>,
}

/// One genome and the fitness it scored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    pub genes: Genome,
    pub fitness: f64,
}

/// The master seed of trial `trial`: the same in every setting, so settings
/// are compared on the same placements and noise (common random numbers).
pub fn trial_seed(master: u64, trial: usize) -> u64 {
    stream_seed(master, Stream::Placement, 1_000_000 + trial as u64)
}

/// Runs one heterogeneous evaluation: robot i runs individual i.
pub struct Evaluator {
    sim: Simulation,
    index: SituationIndex,
    controllers: Vec<LutController>,
}

impl Evaluator {
    pub fn new(cfg: &ExperimentConfig, setting: &Setting) -> Result<Evaluator, ConfigError> {
        let index = cfg.index(setting);
        let sim = Simulation::new(cfg.sim.clone(), cfg.metrics.clone(), index, cfg.fitness.clone())?;
        Ok(Evaluator { sim, index, controllers: Vec::new() })
    }

    /// Evaluates `population` (one genome per robot) in the evaluation seeded `seed`.
    pub fn evaluate(&mut self, population: &[Genome], seed: EvaluationSeed) -> Result<EvaluationOutcome, EvolveError> {
        self.controllers.clear();
        for (index, genes) in population.iter().enumerate() {
            let lut = Lut::from_genes(genes).map_err(|source| EvolveError::Genome { index, source })?;
            self.controllers.push(LutController::new(lut, self.index));
        }
        self.sim.reset(seed)?;
        Ok(self.sim.run(&mut self.controllers))
    }

    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }
}

fn mean_motor(population: &[Genome]) -> (f64, f64) {
    let (mut l, mut r) = (0.0, 0.0);
    for g in population {
        for row in g.chunks_exact(2) {
            l += row[0];
            r += row[1];
        }
    }
    let n = (population.len() * LUT_ROWS) as f64;
    (l / n, r / n)
}

/// Runs one evolutionary trial; `on_generation` is called after each generation.
pub fn run_trial(
    cfg: &ExperimentConfig,
    setting: &Setting,
    trial: usize,
    mut on_generation: impl FnMut(&GenerationRecord),
) -> Result<TrialResult, EvolveError> {
    let seed = trial_seed(cfg.seed, trial);
    let mut ga = Ga::new(cfg.ga_params(setting.mutation), stream_seed(seed, Stream::Ga, 0))?;
    let mut evaluator = Evaluator::new(cfg, setting)?;
    let mut generations = Vec::with_capacity(cfg.generations);
    let mut last_fitness = Vec::new();
    for generation in 0..cfg.generations {
        if generation > 0 {
            ga.tell(&last_fitness)?;
        }
        let population = ga.ask();
        let outcome = evaluator.evaluate(population, EvaluationSeed { trial_seed: seed, index: generation as u64 })?;
        let (mean_left, mean_right) = mean_motor(population);
        let fitness = &outcome.fitness;
        let group = outcome.group_performance();
        let record = GenerationRecord {
            setting: setting.to_string(),
            trial,
            generation,
            group_performance: group,
            best_fitness: fitness.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            mean_fitness: group / fitness.len() as f64,
            mean_left,
            mean_right,
            metrics: outcome.metrics,
        };
        on_generation(&record);
        generations.push(record);
        last_fitness = outcome.fitness;
    }
    let final_population = ga
        .ask()
        .iter()
        .zip(&last_fitness)
        .map(|(genes, &fitness)| Individual { genes: genes.clone(), fitness })
        .collect();
    Ok(TrialResult { setting: setting.to_string(), trial, trial_seed: seed, generations, final_population })
}

/// Hears about progress while trials run on several threads.
pub trait Progress: Sync {
    fn generation_done(&self, _record: &GenerationRecord) {}
    fn trial_done(&self, _result: &TrialResult) {}
}

/// No progress reports.
pub struct Quiet;
impl Progress for Quiet {}

/// Runs every (setting, trial) of `cfg` on `jobs` threads. The results come
/// back in (setting, trial) order whatever the thread timing, and each trial
/// depends only on its own seed, so the output is the same for any `jobs`.
pub fn run_experiment(cfg: &ExperimentConfig, jobs: usize, progress: &dyn Progress) -> Result<Vec<TrialResult>, EvolveError> {
    use rayon::prelude::*;
    let work: Vec<(Setting, usize)> =
        cfg.parsed_settings().into_iter().flat_map(|s| (0..cfg.trials).map(move |t| (s, t))).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .expect("a thread pool of a few threads can always be built");
    pool.install(|| {
        work.par_iter()
            .map(|(setting, trial)| {
                let result = run_trial(cfg, setting, *trial, |r| progress.generation_done(r))?;
                progress.trial_done(&result);
                Ok(result)
            })
            .collect()
    })
}
