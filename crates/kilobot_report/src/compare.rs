//! `kilobots compare`: several evolution runs side by side (the
//! evolvability study). Curves of each run's own evaluations, and, since
//! setups measure behaviour differently (a mixed swarm, or clones), every
//! run's final population re-measured the same two ways on the same fresh
//! placements: as a heterogeneous swarm, and as its fittest individual on
//! every robot.

use crate::plot::PlotError;
use crate::report::mean_sd;
use crate::stats;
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

/// The measures compared, as (column heading, short name).
const MEASURES: [(&str, &str); 5] = [
    ("phototaxis, last generation (own evaluations)", "phototaxis, last generation"),
    ("re-measured swarm: phototaxis", "swarm: phototaxis"),
    ("re-measured swarm: largest cluster", "swarm: largest cluster"),
    ("best individual cloned: phototaxis", "cloned: phototaxis"),
    ("best individual cloned: largest cluster", "cloned: largest cluster"),
];

/// One run's values, one per trial (in its trial order) for each of [`MEASURES`].
struct Measured {
    /// Each trial's (setting, trial seed).
    trials: Vec<(String, u64)>,
    values: [Vec<f64>; 5],
}

fn measure_run(r: &Run) -> Result<Measured, CompareError> {
    let mut m = Measured { trials: Vec::new(), values: Default::default() };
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
        let (sp, sc) = measure(&r.cfg, &setting, &pop).map_err(measured)?;
        let (cp, cc) = measure(&r.cfg, &setting, &vec![best_genes; pop.len()]).map_err(measured)?;
        let own = t.generations.last().map_or(f64::NAN, |g| g.metrics.phototaxis_fraction);
        for (column, v) in m.values.iter_mut().zip([own, sp, sc, cp, cc]) {
            column.push(v);
        }
        m.trials.push((t.setting.to_string(), t.trial_seed));
    }
    Ok(m)
}

/// The two runs' values of one measure as pairs: by trial seed when each
/// run ran each seed once and both ran the same seeds (trial t has the same
/// seed in every setting), else by (setting, trial seed) when both ran the
/// same of those; `None` when the trials do not pair up.
fn paired(a: &Measured, b: &Measured, k: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    /// A trial's key: (setting, trial seed), or the seed alone with an empty setting.
    type Key = (String, u64);
    let by = |m: &Measured, by_setting: bool| -> Vec<(Key, f64)> {
        let key = |t: &Key| if by_setting { t.clone() } else { (String::new(), t.1) };
        m.trials.iter().map(key).zip(m.values[k].iter().copied()).collect()
    };
    stats::paired_by_key(&by(a, false), &by(b, false)).or_else(|| stats::paired_by_key(&by(a, true), &by(b, true)))
}

/// The statistics section of `compare.md`: every measure's mean with its
/// interval per run, then every pair of runs tested on every measure, the
/// p-values Holm-corrected over that whole family.
fn statistics(runs: &[Run], measured: &[Measured]) -> String {
    let mut md = String::from("## Statistics\n\n");
    let _ = writeln!(
        md,
        "Means over trials with 95% bootstrap intervals ({} resamples). For each pair of runs and each measure: the Wilcoxon signed-rank test where both ran the same trial seeds (pairs by seed), the Mann-Whitney U test otherwise, both two-sided; p Holm-corrected over the {} tests of the table; effect: the rank-biserial correlation (positive: the first run higher).\n",
        stats::BOOTSTRAP_RESAMPLES,
        MEASURES.len() * runs.len() * runs.len().saturating_sub(1) / 2
    );
    md.push_str("| run | trials |");
    for (_, short) in MEASURES {
        let _ = write!(md, " {short} |");
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(MEASURES.len()));
    md.push('\n');
    for (r, m) in runs.iter().zip(measured) {
        let _ = write!(md, "| {} | {} |", r.label, m.trials.len());
        for v in &m.values {
            let _ = write!(md, " {} |", stats::bootstrap_mean(v).show(3));
        }
        md.push('\n');
    }
    let mut rows = Vec::new();
    for i in 0..runs.len() {
        for j in i + 1..runs.len() {
            for (k, (_, short)) in MEASURES.iter().enumerate() {
                let (a, b) = (&measured[i], &measured[j]);
                let test = match paired(a, b, k) {
                    Some((x, y)) => stats::wilcoxon_signed_rank(&x, &y),
                    None => stats::mann_whitney_u(&a.values[k], &b.values[k]),
                };
                let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
                let difference = mean(&a.values[k]) - mean(&b.values[k]);
                rows.push((format!("{} vs {}", runs[i].label, runs[j].label), *short, test, difference));
            }
        }
    }
    if rows.is_empty() {
        return md;
    }
    let adjusted = stats::holm(&rows.iter().map(|r| r.2.p).collect::<Vec<_>>());
    md.push_str("\n| runs | measure | test | n | statistic | p | p (Holm) | effect | difference of means |\n|---|---|---|---|---|---|---|---|---|\n");
    for ((pair, short, t, difference), holm) in rows.iter().zip(adjusted) {
        let n = match t.test {
            stats::Test::WilcoxonSignedRank => format!("{} pairs", t.n.0),
            stats::Test::MannWhitneyU => format!("{} + {}", t.n.0, t.n.1),
        };
        let name = if t.exact { format!("{} (exact)", t.test.name()) } else { t.test.name().to_string() };
        let _ = writeln!(
            md,
            "| {pair} | {short} | {name} | {n} | {:.1} | {} | {} | {:+.2} | {difference:+.3} |",
            t.statistic,
            stats::show_p(t.p),
            stats::show_p(holm),
            t.effect
        );
    }
    md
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
    md.push_str("| run | trials | generations | robot-ticks per generation | robot-ticks per trial |");
    for (k, (column, _)) in MEASURES.iter().enumerate() {
        let _ = write!(md, " {column} |");
        if k == 0 {
            md.push_str(" best generation mean |");
        }
    }
    md.push_str("\n|---|---|---|---|---|---|");
    md.push_str(&"---|".repeat(MEASURES.len()));
    md.push('\n');
    let measured = runs.iter().map(measure_run).collect::<Result<Vec<_>, _>>()?;
    for (r, m) in runs.iter().zip(&measured) {
        let curve = crate::plot::summarise(&r.results, |g| g.metrics.phototaxis_fraction);
        let (best_gen, best) = curve
            .values()
            .next()
            .map(|v| {
                v.iter().enumerate().fold((0, f64::NEG_INFINITY), |b, (g, x)| if x.0 > b.1 { (g, x.0) } else { b })
            })
            .unwrap_or((0, f64::NAN));
        let per_gen = r.cfg.robot_ticks_per_generation();
        let _ = write!(
            md,
            "| {} | {} | {} | {:.2e} | {:.2e} |",
            r.label,
            r.results.len(),
            r.cfg.generations,
            per_gen,
            per_gen * r.cfg.generations as f64,
        );
        for (k, v) in m.values.iter().enumerate() {
            let (mean, sd) = mean_sd(v);
            let _ = write!(md, " {mean:.3} ± {sd:.3} |");
            if k == 0 {
                let _ = write!(md, " {best:.3} (gen {best_gen}) |");
            }
        }
        md.push('\n');
    }
    md.push('\n');
    md.push_str(&statistics(runs, &measured));
    Ok(md)
}
