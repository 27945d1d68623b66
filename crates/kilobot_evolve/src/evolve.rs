//! The embedded evolution: the GA of `kilobot_ga` asking, a generation's
//! evaluations (`crate::generation`) scoring, trials in parallel, and the
//! flag that stops them.

use crate::experiment::ExperimentConfig;
use crate::generation::{EvaluationBackend, GenerationScore, score_generation, score_generation_with};
use crate::results::{GenerationRecord, Individual, TrialResult};
use crate::setting::Setting;
use kilobot_controller::LUT_ROWS;
use kilobot_ga::{GaError, Genome, Optimizer};
use kilobot_sim::{ConfigError, PlacementError, Stream, stream_seed};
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
    /// The run was asked to stop in the middle of an evaluation.
    #[error("stopped")]
    Cancelled,
    /// The journal (a run's checkpoints) could not be written or does not
    /// fit the run it is resumed with.
    #[error("checkpoint: {0}")]
    Journal(Box<dyn std::error::Error + Send + Sync>),
}

/// The master seed of trial `trial`: the same in every setting, so settings
/// are compared on the same placements and noise (common random numbers).
pub fn trial_seed(master: u64, trial: usize) -> u64 {
    stream_seed(master, Stream::Placement, 1_000_000 + trial as u64)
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

/// A generation an earlier run finished, as its checkpoint holds it: the
/// row it wrote, and the fitness its population scored (which, told to the
/// GA in order, rebuilds the GA's state exactly).
#[derive(Clone, Debug, PartialEq)]
pub struct FinishedGeneration {
    pub record: GenerationRecord,
    pub fitness: Vec<f64>,
}

/// Where a run keeps its checkpoints: it hears of every finished
/// generation, and gives back what an earlier run of the same config
/// finished, so that a trial resumes instead of starting over.
pub trait Journal: Sync {
    /// The generations of (`setting`, `trial`) that an earlier run finished, in order.
    fn finished(&self, _setting: Setting, _trial: usize) -> Result<Vec<FinishedGeneration>, EvolveError> {
        Ok(Vec::new())
    }

    /// Generation `record.generation` of (`record.setting`, `record.trial`)
    /// is finished; its population scored `fitness`.
    fn generation_finished(&self, _record: &GenerationRecord, _fitness: &[f64]) -> Result<(), EvolveError> {
        Ok(())
    }
}

/// No checkpoints.
pub struct NoJournal;
impl Journal for NoJournal {}

/// What a running trial reports to and is steered by: progress, the
/// checkpoint journal, and the stop flag.
#[derive(Clone, Copy)]
pub struct Hooks<'a> {
    pub progress: &'a dyn Progress,
    pub journal: &'a dyn Journal,
    pub cancel: &'a Cancel,
}

impl<'a> Hooks<'a> {
    /// No progress, no checkpoints, stopped only by `cancel`.
    pub fn new(cancel: &'a Cancel) -> Hooks<'a> {
        Hooks { progress: &Quiet, journal: &NoJournal, cancel }
    }
}

/// Runs one evolutionary trial in this process.
pub fn run_trial(
    cfg: &ExperimentConfig,
    setting: &Setting,
    trial: usize,
    hooks: Hooks<'_>,
) -> Result<TrialResult, EvolveError> {
    run_trial_scored(
        cfg,
        setting,
        trial,
        hooks,
        |_| {},
        |pop, seed, g| score_generation(cfg, setting, pop, seed, g, hooks.cancel),
    )
}

/// As [`run_trial`], each generation's evaluations run one after the other
/// on `backend`; `on_generation` hears of each generation too.
pub fn run_trial_with(
    cfg: &ExperimentConfig,
    setting: &Setting,
    trial: usize,
    backend: &mut dyn EvaluationBackend,
    hooks: Hooks<'_>,
    on_generation: impl FnMut(&GenerationRecord),
) -> Result<TrialResult, EvolveError> {
    run_trial_scored(cfg, setting, trial, hooks, on_generation, |pop, seed, g| {
        score_generation_with(cfg, backend, pop, seed, g)
    })
}

/// As [`run_trial`], each generation scored by `score(population, trial
/// seed, generation)` (e.g. [`crate::generation::score_generation_over`]
/// on evaluations spread over several simulators); `on_generation` hears
/// of each generation too. The GA, the checkpoints and the records are
/// those of every other run, so the same scores give the same bytes.
pub fn run_trial_scored(
    cfg: &ExperimentConfig,
    setting: &Setting,
    trial: usize,
    hooks: Hooks<'_>,
    mut on_generation: impl FnMut(&GenerationRecord),
    mut score: impl FnMut(&[Genome], u64, usize) -> Result<GenerationScore, EvolveError>,
) -> Result<TrialResult, EvolveError> {
    let seed = trial_seed(cfg.seed, trial);
    let finished = hooks.journal.finished(*setting, trial)?;
    let mut ga = Optimizer::new(cfg.optimizer, cfg.ga_params(setting.mutation), stream_seed(seed, Stream::Ga, 0))?;
    let mut generations = Vec::with_capacity(cfg.generations);
    let mut history = Vec::with_capacity(cfg.generations);
    let mut last_fitness = Vec::new();
    let mut snapshots = None;
    for generation in 0..cfg.generations {
        if generation >= finished.len() && hooks.cancel.is_cancelled() {
            break;
        }
        if generation > 0 {
            ga.tell(&last_fitness)?;
        }
        let population = ga.ask();
        let (mean_left, mean_right) = mean_motor(population);
        let (record, fitness) = match finished.get(generation) {
            Some(done) => {
                // Replayed: the rebuilt population must be the one that scored.
                let same = done.record.mean_left.to_bits() == mean_left.to_bits()
                    && done.record.mean_right.to_bits() == mean_right.to_bits()
                    && done.record.generation == generation
                    && done.fitness.len() == population.len();
                if !same {
                    let why = format!(
                        "setting {setting} trial {trial} generation {generation}: the checkpoint does not match what this config evolves (another config or build?)"
                    );
                    return Err(EvolveError::Journal(why.into()));
                }
                (done.record.clone(), done.fitness.clone())
            }
            None => {
                let score = match score(population, seed, generation) {
                    Err(EvolveError::Cancelled) => break,
                    other => other?,
                };
                let fitness = score.fitness;
                snapshots = score.snapshots;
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
                hooks.journal.generation_finished(&record, &fitness)?;
                (record, fitness)
            }
        };
        on_generation(&record);
        hooks.progress.generation_done(&record);
        history
            .push(population.iter().zip(&fitness).map(|(g, &f)| Individual { genes: g.clone(), fitness: f }).collect());
        hooks.progress.population_done(&record, history.last().map_or(&[][..], Vec::as_slice));
        generations.push(record);
        last_fitness = fitness;
    }
    let final_population = ga
        .ask()
        .iter()
        .zip(&last_fitness)
        .map(|(genes, &fitness)| Individual { genes: genes.clone(), fitness })
        .collect();
    // Snapshots belong to the final generation only (a stopped run's last is not).
    let snapshots = snapshots.filter(|_| generations.len() == cfg.generations);
    Ok(TrialResult { setting: *setting, trial, trial_seed: seed, generations, final_population, history, snapshots })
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
    /// Generation `record.generation`'s population, each genome with the
    /// fitness it scored (what a live viewer re-runs and shows).
    fn population_done(&self, _record: &GenerationRecord, _population: &[Individual]) {}
    fn trial_done(&self, _result: &TrialResult) {}
}

/// Several [`Progress`] hearing the same reports, in order.
pub struct Tee<'a>(pub Vec<&'a dyn Progress>);

impl Progress for Tee<'_> {
    fn generation_done(&self, record: &GenerationRecord) {
        self.0.iter().for_each(|p| p.generation_done(record));
    }

    fn population_done(&self, record: &GenerationRecord, population: &[Individual]) {
        self.0.iter().for_each(|p| p.population_done(record, population));
    }

    fn trial_done(&self, result: &TrialResult) {
        self.0.iter().for_each(|p| p.trial_done(result));
    }
}

/// No progress reports.
pub struct Quiet;
impl Progress for Quiet {}

/// Runs every (setting, trial) of `cfg` on `jobs` threads; with several
/// evaluations per generation those run in parallel too. The trials start
/// in (setting, trial) order, each thread taking the next one not yet
/// started, so that they also finish about in that order (a bag written
/// beside the run writes them in that order as they finish). The results
/// come back in (setting, trial) order whatever the thread timing, and each
/// trial depends only on its own seed, so the output is the same for any `jobs`.
pub fn run_experiment(cfg: &ExperimentConfig, jobs: usize, hooks: Hooks<'_>) -> Result<Vec<TrialResult>, EvolveError> {
    run_trials(cfg, &cfg.trial_order(), jobs, hooks)
}

/// [`run_experiment`] of only the (setting, trial) pairs in `work` (a
/// [`crate::Slice`]'s), each exactly as the whole run runs it.
pub fn run_trials(
    cfg: &ExperimentConfig,
    work: &[(Setting, usize)],
    jobs: usize,
    hooks: Hooks<'_>,
) -> Result<Vec<TrialResult>, EvolveError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .expect("a thread pool of a few threads can always be built");
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let done: Vec<std::sync::Mutex<Option<Result<TrialResult, EvolveError>>>> =
        work.iter().map(|_| std::sync::Mutex::new(None)).collect();
    pool.scope(|scope| {
        for _ in 0..jobs.clamp(1, work.len().max(1)) {
            scope.spawn(|_| {
                // After a failure no new trial starts (the first failure in
                // trial order is the one reported).
                while !failed.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((setting, trial)) = work.get(i) else { break };
                    let result = run_trial(cfg, setting, *trial, hooks);
                    match &result {
                        Ok(r) if r.generations.len() == cfg.generations => hooks.progress.trial_done(r),
                        Ok(_) => {}
                        Err(_) => failed.store(true, Ordering::Relaxed),
                    }
                    *done[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
                }
            });
        }
    });
    let mut all = Vec::with_capacity(work.len());
    for slot in done {
        match slot.into_inner().unwrap_or_else(|e| e.into_inner()) {
            Some(result) => all.push(result?),
            // Not started: a trial before it failed.
            None => break,
        }
    }
    // An interrupted run keeps the trials that ran at least one generation.
    Ok(all.into_iter().filter(|r| !r.generations.is_empty()).collect())
}
