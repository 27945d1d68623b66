//! `kilobots compare`: several evolution runs side by side (the
//! evolvability study). Curves of each run's own evaluations, and, since
//! setups measure behaviour differently (a mixed swarm, or clones), every
//! run's final population re-measured the same two ways on the same fresh
//! placements: as a heterogeneous swarm, and as its fittest individual on
//! every robot.

use crate::plot::PlotError;
use crate::report::{final_values, mean_sd};
use kilobot_evolve::{Evaluator, EvolveError, ExperimentConfig, Setting, TrialResult};
use kilobot_sim::EvaluationSeed;
use std::fmt::Write as _;
use std::path::Path;

/// Placements of the common re-measurement (trial seed, indices 0..N).
pub const REMEASURE_SEED: u64 = 424_242;
pub const REMEASURE_EVALUATIONS: u64 = 3;

/// One run to compare: a label, its config and its trials.
pub struct Run {
    pub label: String,
    pub cfg: ExperimentConfig,
    pub results: Vec<TrialResult>,
}

/// Why runs could not be compared.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("re-measuring run '{label}': {source}")]
    Measure { label: String, source: EvolveError },
    #[error("run '{0}': a trial has an empty final population")]
    EmptyPopulation(String),
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// (phototaxis, largest cluster) of `swarm`, averaged over the re-measurement placements.
fn measure(cfg: &ExperimentConfig, setting: &Setting, swarm: &[Vec<f64>]) -> Result<(f64, f64), EvolveError> {
    let mut ev = Evaluator::new(cfg, setting)?;
    let (mut p, mut c) = (0.0, 0.0);
    for k in 0..REMEASURE_EVALUATIONS {
        let m = ev.evaluate(swarm, EvaluationSeed { trial_seed: REMEASURE_SEED, index: k })?.metrics;
        p += m.phototaxis_fraction / REMEASURE_EVALUATIONS as f64;
        c += m.largest_cluster_fraction / REMEASURE_EVALUATIONS as f64;
    }
    Ok((p, c))
}

/// Draws `out/comparison.{png,svg}` and returns the text of `compare.md`.
pub fn compare(runs: &[Run], out: &Path, title: &str) -> Result<String, CompareError> {
    let labelled: Vec<(&str, &[TrialResult])> = runs.iter().map(|r| (r.label.as_str(), &r.results[..])).collect();
    crate::plot::draw_comparison(out, title, &labelled)?;
    let mut md = format!("# {title}: evolvability comparison\n\n![comparison](comparison.png)\n\n");
    md.push_str("Curves: each run's own evaluations (mean over trials, band from lowest to highest trial). Re-measured: every trial's final population on the same ");
    let _ = writeln!(
        md,
        "{REMEASURE_EVALUATIONS} fresh placements, as a heterogeneous swarm and as its fittest individual on every robot.\n"
    );
    md.push_str("| run | trials | generations | robot-ticks per generation | robot-ticks per trial | phototaxis, last generation (own evaluations) | best generation mean | re-measured swarm: phototaxis | re-measured swarm: largest cluster | best individual cloned: phototaxis | best individual cloned: largest cluster |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in runs {
        let trials: Vec<&TrialResult> = r.results.iter().collect();
        let photo = final_values(&trials, |g| g.metrics.phototaxis_fraction);
        let curve = crate::plot::summarise(&r.results, |g| g.metrics.phototaxis_fraction);
        let (best_gen, best) = curve
            .values()
            .next()
            .map(|v| {
                v.iter().enumerate().fold((0, f64::NEG_INFINITY), |b, (g, x)| if x.0 > b.1 { (g, x.0) } else { b })
            })
            .unwrap_or((0, f64::NAN));
        let (mut swarm_p, mut swarm_c, mut clone_p, mut clone_c) = (vec![], vec![], vec![], vec![]);
        for t in &r.results {
            let setting = t.setting;
            let measured = |source| CompareError::Measure { label: r.label.clone(), source };
            let pop: Vec<Vec<f64>> = t.final_population.iter().map(|i| i.genes.clone()).collect();
            let best_genes = t
                .final_population
                .iter()
                .max_by(|a, b| a.fitness.total_cmp(&b.fitness))
                .map(|i| i.genes.clone())
                .ok_or_else(|| CompareError::EmptyPopulation(r.label.clone()))?;
            let (p, c) = measure(&r.cfg, &setting, &pop).map_err(measured)?;
            swarm_p.push(p);
            swarm_c.push(c);
            let (p, c) = measure(&r.cfg, &setting, &vec![best_genes; pop.len()]).map_err(measured)?;
            clone_p.push(p);
            clone_c.push(c);
        }
        let ms = |v: &[f64]| {
            let (m, s) = mean_sd(v);
            format!("{m:.3} ± {s:.3}")
        };
        let per_gen = r.cfg.robot_ticks_per_generation();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.2e} | {:.2e} | {} | {best:.3} (gen {best_gen}) | {} | {} | {} | {} |",
            r.label,
            r.results.len(),
            r.cfg.generations,
            per_gen,
            per_gen * r.cfg.generations as f64,
            ms(&photo),
            ms(&swarm_p),
            ms(&swarm_c),
            ms(&clone_p),
            ms(&clone_c)
        );
    }
    Ok(md)
}
