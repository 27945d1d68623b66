//! The embedded evolution: the GA of `kilobot_ga` asking, the simulation
//! core evaluating in-process, trials in parallel.

use crate::experiment::EvaluationMode;
use crate::experiment::ExperimentConfig;
use crate::setting::Setting;
use kilobot_controller::{LUT_ROWS, Lut, LutController, MotorCommand, Sensors, SituationIndex};
use kilobot_ga::{Ga, GaError, Genome};
use kilobot_sim::{
    ConfigError, EvaluationMetrics, EvaluationOutcome, EvaluationSeed, PlacementError, Simulation, Stream, stream_seed,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// What can stop an evolution run.
#[derive(Debug, thiserror::Error)]
pub enum EvolveError {
    /// The transport of an [`EvaluationBackend`] failed (the ROS 2 graph:
    /// a node missing, a call unanswered).
    #[error(transparent)]
    Transport(Box<dyn std::error::Error + Send + Sync>),
    #[error("{0}")]
    Config(#[from] ConfigError),
    #[error("{0}")]
    Ga(#[from] GaError),
    #[error("{0}")]
    Placement(#[from] PlacementError),
    #[error("genome {index}: {source}")]
    Genome { index: usize, source: kilobot_controller::LutError },
}

/// Behavioural metrics averaged over the evaluations of one generation
/// (exactly one evaluation's metrics with the paper's setup).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeanMetrics {
    pub mean_light_distance_m: f64,
    pub phototaxis_fraction: f64,
    pub clusters: f64,
    pub largest_cluster_fraction: f64,
}

impl MeanMetrics {
    pub fn mean_of(all: &[EvaluationMetrics]) -> MeanMetrics {
        let n = all.len().max(1) as f64;
        let mut m = MeanMetrics::default();
        for e in all {
            m.mean_light_distance_m += e.mean_light_distance_m / n;
            m.phototaxis_fraction += e.phototaxis_fraction / n;
            m.clusters += e.clusters as f64 / n;
            m.largest_cluster_fraction += e.largest_cluster_fraction / n;
        }
        m
    }
}

/// One row of `generations.csv`: one generation of one trial of one setting.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationRecord {
    pub setting: Setting,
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
    pub metrics: MeanMetrics,
}

/// The header of `generations.csv`, in column order.
pub const CSV_HEADER: &str = "setting,trial,generation,group_performance,best_fitness,mean_fitness,mean_left,mean_right,mean_light_distance_m,phototaxis_fraction,clusters,largest_cluster_fraction";

/// `generations.csv`: the header, then one line per setting, trial and generation.
pub fn generations_csv(results: &[TrialResult]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for r in results {
        for g in &r.generations {
            let _ = writeln!(out, "{}", g.csv_line());
        }
    }
    out
}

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
    pub setting: Setting,
    pub trial: usize,
    pub trial_seed: u64,
    pub generations: Vec<GenerationRecord>,
    /// The last evaluated population, with the fitness it scored.
    pub final_population: Vec<Individual>,
    /// Every generation's population and fitness, for recording; not
    /// written to populations/ (empty when read back).
    #[serde(skip)]
    pub history: Vec<Vec<Individual>>,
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
        let sim = cfg.simulation(setting)?;
        Ok(Evaluator { sim, index, controllers: Vec::new() })
    }

    /// Evaluates `population` (one genome per robot) in the evaluation seeded `seed`.
    pub fn evaluate(&mut self, population: &[Genome], seed: EvaluationSeed) -> Result<EvaluationOutcome, EvolveError> {
        self.load(population, seed)?;
        Ok(self.sim.run(&mut self.controllers))
    }

    /// As [`Evaluator::evaluate`], calling `observe` with the simulation at
    /// every tick (before it steps) and once more after the last tick.
    pub fn evaluate_observed(
        &mut self,
        population: &[Genome],
        seed: EvaluationSeed,
        mut observe: impl FnMut(&Simulation),
    ) -> Result<EvaluationOutcome, EvolveError> {
        let outcome = self.evaluate_traced(population, seed, |sim, _, _| observe(sim), |_| {})?;
        observe(&self.sim);
        Ok(outcome)
    }

    /// As [`Evaluator::evaluate`], calling `on_tick(sim, readings, commands)`
    /// every tick, after the controllers answered and before the step, and
    /// `on_end(sim)` after the last tick.
    pub fn evaluate_traced(
        &mut self,
        population: &[Genome],
        seed: EvaluationSeed,
        on_tick: impl FnMut(&Simulation, &[Sensors], &[MotorCommand]),
        mut on_end: impl FnMut(&Simulation),
    ) -> Result<EvaluationOutcome, EvolveError> {
        self.load(population, seed)?;
        let outcome = self.sim.run_observed(&mut self.controllers, on_tick);
        on_end(&self.sim);
        Ok(outcome)
    }

    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// One LUT controller per genome, and the swarm placed for `seed`.
    fn load(&mut self, population: &[Genome], seed: EvaluationSeed) -> Result<(), EvolveError> {
        self.controllers.clear();
        for (index, genes) in population.iter().enumerate() {
            let lut = Lut::from_genes(genes).map_err(|source| EvolveError::Genome { index, source })?;
            self.controllers.push(LutController::new(lut, self.index));
        }
        self.sim.reset(seed)?;
        Ok(())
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

/// What one generation's evaluations gave: each individual's fitness and
/// the behaviour averaged over the evaluations.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationScore {
    pub fitness: Vec<f64>,
    pub metrics: MeanMetrics,
}

/// Evaluates one generation as the config says (SPEC 7, and SPEC 10's options):
///
/// - heterogeneous (the paper): robot i runs individual i; each of the K
///   evaluations is a fresh placement; fitness is the mean over the K;
/// - clonal: individual i is scored by K evaluations in which every robot
///   runs it, fitness = mean group performance / robots. Every individual of
///   a generation meets the same K placements (common random numbers).
///
/// Evaluation k of generation g is seeded (trial seed, g * K + k). The
/// evaluations run in parallel on the current rayon pool and are gathered in
/// order, so the result does not depend on the number of threads.
pub fn score_generation(
    cfg: &ExperimentConfig,
    setting: &Setting,
    population: &[Genome],
    trial_seed: u64,
    generation: usize,
) -> Result<GenerationScore, EvolveError> {
    // Fails only on an invalid config; checked once here so that the
    // per-thread evaluators below cannot fail.
    Evaluator::new(cfg, setting)?;
    let new_evaluator = || Evaluator::new(cfg, setting).expect("config validated above");
    let jobs = generation_jobs(cfg, trial_seed, generation);
    let outcomes: Vec<EvaluationOutcome> = jobs
        .into_par_iter()
        .map_init(new_evaluator, |ev, job| ev.evaluate(&job.swarm(population), job.seed))
        .collect::<Result<_, _>>()?;
    Ok(aggregate(cfg, population.len(), &outcomes))
}

/// As [`score_generation`], one evaluation after the other on `backend`
/// (the ROS 2 graph): the same evaluations, aggregated the same way, so the
/// same numbers.
pub fn score_generation_with(
    cfg: &ExperimentConfig,
    backend: &mut dyn EvaluationBackend,
    population: &[Genome],
    trial_seed: u64,
    generation: usize,
) -> Result<GenerationScore, EvolveError> {
    let jobs = generation_jobs(cfg, trial_seed, generation);
    let outcomes: Vec<EvaluationOutcome> =
        jobs.iter().map(|job| backend.evaluate(&job.swarm(population), job.seed)).collect::<Result<_, _>>()?;
    Ok(aggregate(cfg, population.len(), &outcomes))
}

/// Something that runs one evaluation: robot i runs `swarm[i]`.
pub trait EvaluationBackend {
    fn evaluate(&mut self, swarm: &[Genome], seed: EvaluationSeed) -> Result<EvaluationOutcome, EvolveError>;
}

impl EvaluationBackend for Evaluator {
    fn evaluate(&mut self, swarm: &[Genome], seed: EvaluationSeed) -> Result<EvaluationOutcome, EvolveError> {
        Evaluator::evaluate(self, swarm, seed)
    }
}

/// One evaluation of a generation: which swarm, which seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Job {
    /// `None`: the population as it is; `Some(i)`: individual i on every robot.
    pub clone_of: Option<usize>,
    pub seed: EvaluationSeed,
}

impl Job {
    /// The genomes of this evaluation, robot i's at index i.
    pub fn swarm<'a>(&self, population: &'a [Genome]) -> std::borrow::Cow<'a, [Genome]> {
        match self.clone_of {
            None => std::borrow::Cow::Borrowed(population),
            Some(i) => std::borrow::Cow::Owned(vec![population[i].clone(); population.len()]),
        }
    }
}

/// The evaluations of generation `generation`, in the order their outcomes
/// are aggregated (and their simulated time laid out in a bag): one per
/// placement k (seeded trial seed, g K + k), for each individual in turn
/// when clonal. There are [`ExperimentConfig::runs_per_generation`] of them.
pub fn generation_jobs(cfg: &ExperimentConfig, trial_seed: u64, generation: usize) -> Vec<Job> {
    let k = cfg.evaluations_per_generation;
    let n = cfg.sim.robots.count;
    let seed = |e: usize| EvaluationSeed { trial_seed, index: (generation * k + e) as u64 };
    match cfg.evaluation {
        EvaluationMode::Heterogeneous => (0..k).map(|e| Job { clone_of: None, seed: seed(e) }).collect(),
        EvaluationMode::Clonal => (0..n * k).map(|j| Job { clone_of: Some(j / k), seed: seed(j % k) }).collect(),
    }
}

/// The one evaluation of a generation that is shown (arena snapshots) and
/// recorded (a bag's traffic): its first placement, run by the population
/// (heterogeneous) or by the fittest individual's clones (clonal; the first
/// of equals).
#[derive(Clone, Debug, PartialEq)]
pub struct ShownEvaluation {
    /// Its position among [`generation_jobs`], which is also its slot on a bag's timeline.
    pub position: usize,
    pub swarm: Vec<Genome>,
    pub seed: EvaluationSeed,
}

/// The [`ShownEvaluation`] of generation `generation`, whose population scored `population`.
pub fn shown_evaluation(
    cfg: &ExperimentConfig,
    population: &[Individual],
    trial_seed: u64,
    generation: usize,
) -> ShownEvaluation {
    let genomes: Vec<Genome> = population.iter().map(|i| i.genes.clone()).collect();
    let position = match cfg.evaluation {
        EvaluationMode::Heterogeneous => 0,
        EvaluationMode::Clonal => {
            let best = population
                .iter()
                .enumerate()
                .max_by(|(ia, a), (ib, b)| a.fitness.total_cmp(&b.fitness).then(ib.cmp(ia)))
                .map_or(0, |(i, _)| i);
            best * cfg.evaluations_per_generation
        }
    };
    let job = generation_jobs(cfg, trial_seed, generation)[position];
    ShownEvaluation { position, swarm: job.swarm(&genomes).into_owned(), seed: job.seed }
}

/// Fitness per individual and mean behaviour from a generation's outcomes,
/// in the order of [`generation_jobs`].
fn aggregate(cfg: &ExperimentConfig, n: usize, outcomes: &[EvaluationOutcome]) -> GenerationScore {
    let k = cfg.evaluations_per_generation;
    let fitness = match cfg.evaluation {
        EvaluationMode::Heterogeneous => {
            let mut fitness = vec![0.0; n];
            for o in outcomes {
                for (f, x) in fitness.iter_mut().zip(&o.fitness) {
                    *f += x / k as f64;
                }
            }
            fitness
        }
        EvaluationMode::Clonal => outcomes
            .chunks(k)
            .map(|runs| runs.iter().map(|o| o.group_performance() / n as f64).sum::<f64>() / k as f64)
            .collect(),
    };
    let metrics: Vec<EvaluationMetrics> = outcomes.iter().map(|o| o.metrics).collect();
    GenerationScore { fitness, metrics: MeanMetrics::mean_of(&metrics) }
}

/// Runs one evolutionary trial; `on_generation` is called after each generation.
pub fn run_trial(
    cfg: &ExperimentConfig,
    setting: &Setting,
    trial: usize,
    cancel: &Cancel,
    on_generation: impl FnMut(&GenerationRecord),
) -> Result<TrialResult, EvolveError> {
    run_trial_scored(cfg, setting, trial, cancel, on_generation, |pop, seed, g| {
        score_generation(cfg, setting, pop, seed, g)
    })
}

/// As [`run_trial`], each generation's evaluations run one after the other on `backend`.
pub fn run_trial_with(
    cfg: &ExperimentConfig,
    setting: &Setting,
    trial: usize,
    backend: &mut dyn EvaluationBackend,
    cancel: &Cancel,
    on_generation: impl FnMut(&GenerationRecord),
) -> Result<TrialResult, EvolveError> {
    run_trial_scored(cfg, setting, trial, cancel, on_generation, |pop, seed, g| {
        score_generation_with(cfg, backend, pop, seed, g)
    })
}

fn run_trial_scored(
    cfg: &ExperimentConfig,
    setting: &Setting,
    trial: usize,
    cancel: &Cancel,
    mut on_generation: impl FnMut(&GenerationRecord),
    mut score: impl FnMut(&[Genome], u64, usize) -> Result<GenerationScore, EvolveError>,
) -> Result<TrialResult, EvolveError> {
    let seed = trial_seed(cfg.seed, trial);
    let mut ga = Ga::new(cfg.ga_params(setting.mutation), stream_seed(seed, Stream::Ga, 0))?;
    let mut generations = Vec::with_capacity(cfg.generations);
    let mut history = Vec::with_capacity(cfg.generations);
    let mut last_fitness = Vec::new();
    for generation in 0..cfg.generations {
        if cancel.is_cancelled() {
            break;
        }
        if generation > 0 {
            ga.tell(&last_fitness)?;
        }
        let population = ga.ask();
        let score = score(population, seed, generation)?;
        let (mean_left, mean_right) = mean_motor(population);
        let fitness = &score.fitness;
        let group: f64 = fitness.iter().sum();
        let record = GenerationRecord {
            setting: *setting,
            trial,
            generation,
            group_performance: group,
            best_fitness: fitness.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            mean_fitness: group / fitness.len() as f64,
            mean_left,
            mean_right,
            metrics: score.metrics,
        };
        on_generation(&record);
        generations.push(record);
        history.push(
            population.iter().zip(&score.fitness).map(|(g, &f)| Individual { genes: g.clone(), fitness: f }).collect(),
        );
        last_fitness = score.fitness;
    }
    let final_population = ga
        .ask()
        .iter()
        .zip(&last_fitness)
        .map(|(genes, &fitness)| Individual { genes: genes.clone(), fitness })
        .collect();
    Ok(TrialResult { setting: *setting, trial, trial_seed: seed, generations, final_population, history })
}

/// A request to stop, shared by whoever asks (a Ctrl-C handler) and every
/// trial: once cancelled, each trial stops before its next generation,
/// keeping what it has, so that the results and the bag are still written.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A flag not yet raised.
    pub fn new() -> Cancel {
        Cancel::default()
    }

    /// Raises the flag; returns whether it was raised before.
    pub fn cancel(&self) -> bool {
        self.0.swap(true, Ordering::SeqCst)
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Hears about progress while trials run on several threads.
pub trait Progress: Sync {
    fn generation_done(&self, _record: &GenerationRecord) {}
    fn trial_done(&self, _result: &TrialResult) {}
}

/// No progress reports.
pub struct Quiet;
impl Progress for Quiet {}

/// Runs every (setting, trial) of `cfg` on `jobs` threads; with several
/// evaluations per generation those run in parallel too. The results come
/// back in (setting, trial) order whatever the thread timing, and each trial
/// depends only on its own seed, so the output is the same for any `jobs`.
pub fn run_experiment(
    cfg: &ExperimentConfig,
    jobs: usize,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<Vec<TrialResult>, EvolveError> {
    let work: Vec<(Setting, usize)> =
        cfg.settings.iter().flat_map(|&s| (0..cfg.trials).map(move |t| (s, t))).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .expect("a thread pool of a few threads can always be built");
    let all: Vec<TrialResult> = pool.install(|| {
        work.par_iter()
            .map(|(setting, trial)| {
                let result = run_trial(cfg, setting, *trial, cancel, |r| progress.generation_done(r))?;
                if !result.generations.is_empty() {
                    progress.trial_done(&result);
                }
                Ok(result)
            })
            .collect::<Result<_, EvolveError>>()
    })?;
    // An interrupted run keeps the trials that ran at least one generation.
    Ok(all.into_iter().filter(|r| !r.generations.is_empty()).collect())
}
