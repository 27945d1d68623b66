//! One generation's evaluations: the in-process [`Evaluator`], which
//! evaluations a generation runs and in what order ([`generation_jobs`]),
//! which of them repeat another and need not run ([`GenerationPlan`]),
//! the one that is shown and recorded ([`shown_evaluation`]), and their
//! outcomes aggregated into each individual's fitness ([`score_generation`],
//! in parallel, or [`score_generation_with`] on any [`EvaluationBackend`]).

use crate::evolve::{Cancel, EvolveError};
use crate::experiment::{EvaluationMode, ExperimentConfig};
use crate::results::{Individual, MeanMetrics};
use crate::setting::Setting;
use kilobot_controller::{Lut, LutController, MotorCommand, Sensors, SituationIndex};
use kilobot_ga::Genome;
use kilobot_sim::{ConfigError, EvaluationMetrics, EvaluationOutcome, EvaluationSeed, Frame, Simulation};
use rayon::prelude::*;
use std::ops::ControlFlow;

/// Runs one heterogeneous evaluation: robot i runs individual i.
pub struct Evaluator {
    sim: Simulation,
    index: SituationIndex,
    controllers: Vec<LutController>,
    cancel: Cancel,
}

/// Ticks between two looks at the cancel flag (a fraction of a millisecond).
const CANCEL_EVERY: u64 = 64;

impl Evaluator {
    pub fn new(cfg: &ExperimentConfig, setting: &Setting) -> Result<Evaluator, ConfigError> {
        let index = cfg.index(setting);
        let sim = cfg.simulation(setting)?;
        Ok(Evaluator { sim, index, controllers: Vec::new(), cancel: Cancel::new() })
    }

    /// The same evaluator, stopping an evaluation within a few ticks once
    /// `cancel` is raised (the evaluation then fails with `Cancelled`).
    pub fn with_cancel(mut self, cancel: &Cancel) -> Evaluator {
        self.cancel = cancel.clone();
        self
    }

    /// Evaluates `population` (one genome per robot) in the evaluation seeded `seed`.
    pub fn evaluate(&mut self, population: &[Genome], seed: EvaluationSeed) -> Result<EvaluationOutcome, EvolveError> {
        self.evaluate_traced(population, seed, |_, _, _| {}, |_| {})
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
        mut on_tick: impl FnMut(&Simulation, &[Sensors], &[MotorCommand]),
        mut on_end: impl FnMut(&Simulation),
    ) -> Result<EvaluationOutcome, EvolveError> {
        self.load(population, seed)?;
        let cancel = &self.cancel;
        let outcome = self.sim.run_observed(&mut self.controllers, |sim, s, c| {
            if sim.tick() % CANCEL_EVERY == 0 && cancel.is_cancelled() {
                return ControlFlow::Break(());
            }
            on_tick(sim, s, c);
            ControlFlow::Continue(())
        });
        let outcome = outcome.ok_or(EvolveError::Cancelled)?;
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

/// What one generation's evaluations gave: each individual's fitness and
/// the behaviour averaged over the evaluations.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationScore {
    pub fitness: Vec<f64>,
    pub metrics: MeanMetrics,
    /// The arena snapshots of the shown evaluation, captured as it ran: in
    /// [`score_generation`]'s final generation when the shown evaluation is
    /// known before the generation runs (heterogeneous), else `None`.
    pub snapshots: Option<Vec<Frame>>,
}

/// Evaluates one generation as the config says (MODEL.md §7, and MODEL.md §10's options):
///
/// - heterogeneous (the paper): robot i runs individual i; each of the K
///   evaluations is a fresh placement; fitness is the mean over the K;
/// - clonal: individual i is scored by K evaluations in which every robot
///   runs it, fitness = mean group performance / robots. Every individual of
///   a generation meets the same K placements (common random numbers).
///
/// Evaluation k of generation g is seeded (trial seed, g * K + k). Each
/// distinct evaluation runs once ([`GenerationPlan`]: a clonal generation's
/// repeated genomes). They run in parallel on the current rayon pool and
/// are gathered in order, so the result does not depend on the number of
/// threads.
pub fn score_generation(
    cfg: &ExperimentConfig,
    setting: &Setting,
    population: &[Genome],
    trial_seed: u64,
    generation: usize,
    cancel: &Cancel,
) -> Result<GenerationScore, EvolveError> {
    // Fails only on an invalid config; checked once here so that the
    // per-thread evaluators below cannot fail.
    Evaluator::new(cfg, setting)?;
    let new_evaluator = || Evaluator::new(cfg, setting).expect("config validated above").with_cancel(cancel);
    let plan = GenerationPlan::new(cfg, population, trial_seed, generation);
    // The final generation's shown evaluation is captured as it runs, when
    // it is known in advance, instead of being run again for the figures.
    let shown = shown_in_advance(cfg).filter(|_| generation + 1 == cfg.generations).map(|p| plan.of[p]);
    let runs: Vec<(EvaluationOutcome, Option<Vec<Frame>>)> = plan
        .distinct
        .par_iter()
        .enumerate()
        .map_init(new_evaluator, |ev, (d, job)| {
            let swarm = job.swarm(population);
            if shown == Some(d) {
                capture_frames(cfg, ev, &swarm, job.seed).map(|(o, frames)| (o, Some(frames)))
            } else {
                ev.evaluate(&swarm, job.seed).map(|o| (o, None))
            }
        })
        .collect::<Result<_, _>>()?;
    let (outcomes, mut frames): (Vec<EvaluationOutcome>, Vec<Option<Vec<Frame>>>) = runs.into_iter().unzip();
    let mut score = aggregate(cfg, population.len(), &plan.spread(&outcomes));
    score.snapshots = frames.iter_mut().find_map(Option::take);
    Ok(score)
}

/// Runs one evaluation on `evaluator` and captures the swarm at
/// `cfg.snapshots()` (before the step of each such tick, and after the last
/// tick): the same outcome as [`Evaluator::evaluate`], and the frames.
pub fn capture_frames(
    cfg: &ExperimentConfig,
    evaluator: &mut Evaluator,
    swarm: &[Genome],
    seed: EvaluationSeed,
) -> Result<(EvaluationOutcome, Vec<Frame>), EvolveError> {
    let ticks = cfg.snapshots();
    let link = cfg.metrics.cluster_link_m;
    let mut frames = Vec::with_capacity(ticks.len());
    let outcome = evaluator.evaluate_observed(swarm, seed, |sim| {
        if ticks.contains(&sim.tick()) {
            frames.push(Frame::of(sim, link));
        }
    })?;
    Ok((outcome, frames))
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
    let plan = GenerationPlan::new(cfg, population, trial_seed, generation);
    let outcomes: Vec<EvaluationOutcome> =
        plan.distinct.iter().map(|job| backend.evaluate(&job.swarm(population), job.seed)).collect::<Result<_, _>>()?;
    Ok(aggregate(cfg, population.len(), &plan.spread(&outcomes)))
}

/// As [`score_generation`], the generation's distinct evaluations, as
/// (swarm, seed) pairs in [`generation_jobs`] order ([`GenerationPlan`]),
/// handed to `evaluate_all` at once (which may run them anywhere, side by
/// side) and its outcomes, in the same order, aggregated the same way.
pub fn score_generation_over(
    cfg: &ExperimentConfig,
    population: &[Genome],
    trial_seed: u64,
    generation: usize,
    evaluate_all: impl FnOnce(Vec<(Vec<Genome>, EvaluationSeed)>) -> Result<Vec<EvaluationOutcome>, EvolveError>,
) -> Result<GenerationScore, EvolveError> {
    let plan = GenerationPlan::new(cfg, population, trial_seed, generation);
    let work = plan.distinct.iter().map(|job| (job.swarm(population).into_owned(), job.seed)).collect();
    let outcomes = evaluate_all(work)?;
    if outcomes.len() != plan.distinct.len() {
        let why = format!("{} outcomes for {} evaluations", outcomes.len(), plan.distinct.len());
        return Err(EvolveError::Transport(why.into()));
    }
    Ok(aggregate(cfg, population.len(), &plan.spread(&outcomes)))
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

/// A generation's evaluations with each repeat run once: two jobs with the
/// same seed and the same swarm, bit for bit, have the same outcome (an
/// evaluation is a pure function of them), so only the first is run and
/// its outcome stands for both. This happens in clonal generations, whose
/// individuals all meet the same placements: the GA copies parents
/// unchanged (elites, tournament winners without crossover or mutation),
/// and a population without mutation soon holds a few genomes many times
/// over. A heterogeneous generation's jobs have distinct seeds, so none
/// repeats. The scores are those of running every job.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationPlan {
    /// The jobs to run: the first of each kind, in [`generation_jobs`] order.
    pub distinct: Vec<Job>,
    /// For each of [`generation_jobs`], the index in `distinct` of the job that gives its outcome.
    pub of: Vec<usize>,
}

impl GenerationPlan {
    /// The plan of generation `generation` of the trial seeded `trial_seed`, evaluating `population`.
    pub fn new(cfg: &ExperimentConfig, population: &[Genome], trial_seed: u64, generation: usize) -> GenerationPlan {
        let jobs = generation_jobs(cfg, trial_seed, generation);
        // Genes compared as bits: -0 and 0 are not assumed to drive alike.
        let key = |job: &Job| {
            (job.seed.index, job.clone_of.map(|i| population[i].iter().map(|g| g.to_bits()).collect::<Vec<u64>>()))
        };
        let mut first = std::collections::HashMap::new();
        let (mut distinct, mut of) = (Vec::new(), Vec::with_capacity(jobs.len()));
        for job in jobs {
            let d = *first.entry(key(&job)).or_insert_with(|| {
                distinct.push(job);
                distinct.len() - 1
            });
            of.push(d);
        }
        GenerationPlan { distinct, of }
    }

    /// Every job's outcome, in [`generation_jobs`] order, from those of the distinct jobs.
    pub fn spread(&self, outcomes: &[EvaluationOutcome]) -> Vec<EvaluationOutcome> {
        self.of.iter().map(|&d| outcomes[d].clone()).collect()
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

/// The position of the shown evaluation among a generation's jobs when it
/// does not depend on the generation's fitness: the first placement of a
/// heterogeneous generation. A clonal generation shows its fittest clone.
fn shown_in_advance(cfg: &ExperimentConfig) -> Option<usize> {
    match cfg.evaluation {
        EvaluationMode::Heterogeneous => Some(0),
        EvaluationMode::Clonal => None,
    }
}

/// The [`ShownEvaluation`] of generation `generation`, whose population scored `population`.
pub fn shown_evaluation(
    cfg: &ExperimentConfig,
    population: &[Individual],
    trial_seed: u64,
    generation: usize,
) -> ShownEvaluation {
    let genomes: Vec<Genome> = population.iter().map(|i| i.genes.clone()).collect();
    // Else the fittest clone: its first placement.
    let position = shown_in_advance(cfg).unwrap_or_else(|| {
        let best = population
            .iter()
            .enumerate()
            .max_by(|(ia, a), (ib, b)| a.fitness.total_cmp(&b.fitness).then(ib.cmp(ia)))
            .map_or(0, |(i, _)| i);
        best * cfg.evaluations_per_generation
    });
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
    GenerationScore { fitness, metrics: MeanMetrics::mean_of(&metrics), snapshots: None }
}
