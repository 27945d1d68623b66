//! A generation runs each distinct evaluation once. In a clonal generation
//! every individual meets the same placements, so two individuals with the
//! same genes (the GA copies parents unchanged) have the same evaluations;
//! only the first is run, and its outcome stands for the other. These tests
//! check that the repeats are found (and nothing else is taken for one),
//! that every transport runs only the distinct ones, and that the scores are
//! those of running every evaluation.

use kilobot_evolve::generation::{
    GenerationPlan, Job, generation_jobs, score_generation, score_generation_over, score_generation_with,
};
use kilobot_evolve::{Cancel, EvaluationBackend, EvaluationMode, Evaluator, EvolveError};
use kilobot_evolve::{ExperimentConfig, Overrides, Setting, SimOverrides};
use kilobot_ga::Genome;
use kilobot_sim::{EvaluationOutcome, EvaluationSeed};
use rand::{Rng, SeedableRng};

const ROBOTS: usize = 8;
const PLACEMENTS: usize = 2;

fn config(evaluation: EvaluationMode) -> (ExperimentConfig, Setting) {
    let setting: Setting = "NDM".parse().unwrap();
    let o = Overrides {
        settings: vec![setting],
        trials: Some(1),
        generations: Some(3),
        sim: SimOverrides { ticks: Some(200), robots: Some(ROBOTS), ..SimOverrides::default() },
        seed: Some(11),
        evaluation: Some(evaluation),
        evaluations_per_generation: Some(PLACEMENTS),
        ..Overrides::default()
    };
    (ExperimentConfig::load("exp1a").unwrap().with_overrides(&o).unwrap(), setting)
}

fn random_genome(rng: &mut impl Rng, len: usize) -> Genome {
    (0..len).map(|_| rng.random_range(0.0..1.0)).collect()
}

/// Eight individuals of five kinds: A B A C B A D A', where A' differs from
/// A only in the sign of a zero gene (so it is not taken for a repeat: the
/// plan compares genes as bits).
fn population_with_repeats() -> Vec<Genome> {
    let len = kilobot_controller::GENOME_LEN;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    let mut a = random_genome(&mut rng, len);
    a[4] = 0.0;
    let (b, c, d) = (random_genome(&mut rng, len), random_genome(&mut rng, len), random_genome(&mut rng, len));
    let mut a_neg = a.clone();
    a_neg[4] = -0.0;
    let pop = vec![a.clone(), b.clone(), a.clone(), c, b, a, d, a_neg];
    assert_eq!(pop.len(), ROBOTS);
    pop
}

/// An evaluation backend that runs what it is asked and notes each request.
struct Counting {
    evaluator: Evaluator,
    asked: Vec<(Vec<Genome>, EvaluationSeed)>,
}

impl EvaluationBackend for Counting {
    fn evaluate(&mut self, swarm: &[Genome], seed: EvaluationSeed) -> Result<EvaluationOutcome, EvolveError> {
        self.asked.push((swarm.to_vec(), seed));
        self.evaluator.evaluate(swarm, seed)
    }
}

#[test]
fn a_clonal_plan_runs_each_genome_and_placement_once() {
    let (cfg, _) = config(EvaluationMode::Clonal);
    let pop = population_with_repeats();
    let plan = GenerationPlan::new(&cfg, &pop, 5, 1);
    let jobs = generation_jobs(&cfg, 5, 1);
    assert_eq!(jobs.len(), ROBOTS * PLACEMENTS);
    // Kinds A B C D A': five, each at both placements.
    assert_eq!(plan.distinct.len(), 5 * PLACEMENTS, "{:?}", plan.distinct);
    assert_eq!(plan.of.len(), jobs.len());
    for (job, &d) in jobs.iter().zip(&plan.of) {
        let standing_in: &Job = &plan.distinct[d];
        assert_eq!(standing_in.seed, job.seed, "a job stood in for by another placement");
        let (mine, its) = (&pop[job.clone_of.unwrap()], &pop[standing_in.clone_of.unwrap()]);
        assert!(mine.iter().zip(its).all(|(x, y)| x.to_bits() == y.to_bits()), "stood in for by other genes");
    }
    // The first of each kind is the one run: individual 0 for A, 1 for B, 7 for A'.
    let firsts: Vec<usize> = plan.distinct.iter().map(|j| j.clone_of.unwrap()).collect();
    assert_eq!(firsts, [0, 0, 1, 1, 3, 3, 6, 6, 7, 7]);
}

#[test]
fn a_heterogeneous_plan_runs_every_placement() {
    let (cfg, _) = config(EvaluationMode::Heterogeneous);
    let pop = population_with_repeats();
    let plan = GenerationPlan::new(&cfg, &pop, 5, 1);
    assert_eq!(plan.distinct, generation_jobs(&cfg, 5, 1));
    assert_eq!(plan.of, (0..PLACEMENTS).collect::<Vec<_>>());
}

#[test]
fn every_transport_runs_only_the_distinct_evaluations_and_scores_as_if_it_ran_all() {
    let (cfg, setting) = config(EvaluationMode::Clonal);
    let pop = population_with_repeats();
    let (seed, generation) = (5, 1);
    let plan = GenerationPlan::new(&cfg, &pop, seed, generation);

    // What running every job would give: each individual's fitness is the
    // mean over the placements of its clone swarm's group performance per robot.
    let mut ev = Evaluator::new(&cfg, &setting).unwrap();
    let expected: Vec<f64> = (0..ROBOTS)
        .map(|i| {
            let swarm = vec![pop[i].clone(); ROBOTS];
            let runs = generation_jobs(&cfg, seed, generation).into_iter().filter(|j| j.clone_of == Some(i));
            runs.map(|j| ev.evaluate(&swarm, j.seed).unwrap().group_performance() / ROBOTS as f64).sum::<f64>()
                / PLACEMENTS as f64
        })
        .collect();

    let mut backend = Counting { evaluator: Evaluator::new(&cfg, &setting).unwrap(), asked: Vec::new() };
    let serial = score_generation_with(&cfg, &mut backend, &pop, seed, generation).unwrap();
    assert_eq!(backend.asked.len(), plan.distinct.len(), "the serial backend ran repeats");

    let mut handed = 0;
    let over = score_generation_over(&cfg, &pop, seed, generation, |work| {
        handed = work.len();
        let mut ev = Evaluator::new(&cfg, &setting).unwrap();
        work.iter().map(|(swarm, seed)| ev.evaluate(swarm, *seed)).collect()
    })
    .unwrap();
    assert_eq!(handed, plan.distinct.len(), "the dispatcher was handed repeats");

    let parallel = score_generation(&cfg, &setting, &pop, seed, generation, &Cancel::new()).unwrap();
    let bits = |f: &[f64]| f.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&serial.fitness), bits(&expected));
    assert_eq!(bits(&over.fitness), bits(&expected));
    assert_eq!(bits(&parallel.fitness), bits(&expected));
    assert_eq!(serial, over);
    assert_eq!(serial, parallel);
}

#[test]
fn a_dispatcher_answering_for_every_job_instead_of_the_distinct_ones_is_an_error() {
    let (cfg, setting) = config(EvaluationMode::Clonal);
    let pop = population_with_repeats();
    let r = score_generation_over(&cfg, &pop, 5, 1, |work| {
        let mut ev = Evaluator::new(&cfg, &setting).unwrap();
        let one = ev.evaluate(&work[0].0, work[0].1).unwrap();
        Ok(vec![one; ROBOTS * PLACEMENTS])
    });
    let e = r.unwrap_err().to_string();
    assert!(e.contains("16 outcomes for 10 evaluations"), "{e}");
}
