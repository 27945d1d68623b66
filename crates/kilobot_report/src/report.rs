//! `report.md`: the figures of a run, a table of the final generation per
//! setting (mean and standard deviation over trials), and when each setting
//! converged.

use kilobot_evolve::{ExperimentConfig, GenerationRecord, Setting, TrialResult};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Mean and sample standard deviation.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n.max(1.0);
    let var = if v.len() > 1 { v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, var.sqrt())
}

/// The trials of each setting, in the config's setting order.
/// Settings the config does not list follow, in the order of their names.
pub fn by_setting<'a>(cfg: &ExperimentConfig, results: &'a [TrialResult]) -> Vec<(Setting, Vec<&'a TrialResult>)> {
    let mut map: BTreeMap<String, (Setting, Vec<&TrialResult>)> = BTreeMap::new();
    for r in results {
        map.entry(r.setting.to_string()).or_insert_with(|| (r.setting, Vec::new())).1.push(r);
    }
    let mut out: Vec<(Setting, Vec<&TrialResult>)> = Vec::new();
    for s in &cfg.settings {
        if let Some(v) = map.remove(&s.to_string()) {
            out.push(v);
        }
    }
    out.extend(map.into_values());
    out
}

/// A quantity of the final generation over the trials of one setting.
pub fn final_values(trials: &[&TrialResult], f: impl Fn(&GenerationRecord) -> f64) -> Vec<f64> {
    trials.iter().filter_map(|t| t.generations.last()).map(f).collect()
}

/// The trial-mean group performance per generation.
pub fn mean_curve(trials: &[&TrialResult]) -> Vec<f64> {
    let gens = trials.iter().map(|t| t.generations.len()).min().unwrap_or(0);
    (0..gens)
        .map(|g| trials.iter().map(|t| t.generations[g].group_performance).sum::<f64>() / trials.len() as f64)
        .collect()
}

/// When the trial-mean group performance converged: the first generation
/// whose trailing 5-generation average reaches 95% of the rise from the
/// start (mean of generations 0-4) to the end (mean of the last 10%, at
/// least 5 generations). `None` when it rose by less than 2%.
pub fn convergence_generation(curve: &[f64]) -> Option<usize> {
    if curve.len() < 10 {
        return None;
    }
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let start = mean(&curve[..5]);
    let tail = (curve.len() / 10).max(5);
    let end = mean(&curve[curve.len() - tail..]);
    if end <= start * 1.02 {
        return None;
    }
    let target = start + 0.95 * (end - start);
    (4..curve.len()).find(|&g| mean(&curve[g - 4..=g]) >= target)
}

fn cell(v: &[f64], digits: usize) -> String {
    let (m, sd) = mean_sd(v);
    format!("{m:.digits$} ± {sd:.digits$}")
}

/// The final-generation table of one experiment, as Markdown.
pub fn final_table(cfg: &ExperimentConfig, results: &[TrialResult]) -> String {
    let mut out = String::from(
        "| setting | group performance | phototaxis fraction | largest cluster | clusters | distance to light (m) | mean left | mean right | convergence generation |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for (setting, trials) in by_setting(cfg, results) {
        let conv =
            convergence_generation(&mean_curve(&trials)).map_or("none (rise < 2%)".to_string(), |g| g.to_string());
        let _ = writeln!(
            out,
            "| {setting} | {} | {} | {} | {} | {} | {} | {} | {conv} |",
            cell(&final_values(&trials, |g| g.group_performance), 0),
            cell(&final_values(&trials, |g| g.metrics.phototaxis_fraction), 3),
            cell(&final_values(&trials, |g| g.metrics.largest_cluster_fraction), 3),
            cell(&final_values(&trials, |g| g.metrics.clusters), 1),
            cell(&final_values(&trials, |g| g.metrics.mean_light_distance_m), 3),
            cell(&final_values(&trials, |g| g.mean_left), 3),
            cell(&final_values(&trials, |g| g.mean_right), 3),
        );
    }
    out
}

/// The final generation's means with their 95% bootstrap intervals, per
/// setting, as Markdown: what [`final_table`]'s spreads are not.
pub fn interval_table(cfg: &ExperimentConfig, results: &[TrialResult]) -> String {
    let mut out = format!(
        "Means over trials with 95% bootstrap intervals ({} resamples):\n\n| setting | trials | group performance | phototaxis fraction | largest cluster |\n|---|---|---|---|---|\n",
        crate::stats::BOOTSTRAP_RESAMPLES
    );
    let interval = |v: &[f64], digits: usize| crate::stats::bootstrap_mean(v).show(digits);
    for (setting, trials) in by_setting(cfg, results) {
        let _ = writeln!(
            out,
            "| {setting} | {} | {} | {} | {} |",
            trials.len(),
            interval(&final_values(&trials, |g| g.group_performance), 0),
            interval(&final_values(&trials, |g| g.metrics.phototaxis_fraction), 3),
            interval(&final_values(&trials, |g| g.metrics.largest_cluster_fraction), 3),
        );
    }
    out
}

/// `report.md` of one experiment folder; `figures` is the figures folder relative to the report.
pub fn experiment_report(cfg: &ExperimentConfig, results: &[TrialResult], figures: &str) -> String {
    let mut out = String::new();
    let trials = results.iter().map(|r| r.trial).max().map_or(0, |t| t + 1);
    let _ = writeln!(out, "# {}: {}\n", cfg.name, cfg.description);
    let _ = writeln!(
        out,
        "{trials} trials x {} generations x {} ticks, {} robots, {} evaluation x {}, optimizer {}, physics {}, seed {}, config hash {}.\n",
        cfg.generations,
        cfg.sim.ticks,
        cfg.sim.robots.count,
        cfg.evaluation,
        cfg.evaluations_per_generation,
        cfg.optimizer,
        cfg.sim.physics.backend,
        cfg.seed,
        cfg.config_hash()
    );
    let _ = writeln!(out, "Curves: mean over trials, band from the lowest to the highest trial.\n");
    let _ = writeln!(out, "## Group performance\n\n![group performance]({figures}/group_performance.png)\n");
    let _ = writeln!(out, "## Evolved motor speeds\n\n![motor speeds]({figures}/motor_speeds.png)\n");
    let _ = writeln!(
        out,
        "## Behaviour at the end of each evaluation\n\nPhototaxis fraction: robots within {} m of the nearest light that is on ({}), largest cluster: share of robots in the largest group of centres within {} m.\n\n![behaviour]({figures}/behaviour.png)\n",
        if cfg.task == kilobot_controller::Task::Positive { cfg.metrics.near_light_m } else { cfg.metrics.far_light_m },
        if cfg.task == kilobot_controller::Task::Positive {
            "positive task"
        } else {
            "negative task: farther than that"
        },
        cfg.metrics.cluster_link_m
    );
    let _ = writeln!(out, "## Final generation (generation {}), mean ± sd over trials\n", cfg.generations - 1);
    out.push_str(&final_table(cfg, results));
    out.push('\n');
    out.push_str(&interval_table(cfg, results));
    let _ = writeln!(
        out,
        "\nConvergence generation: the first generation whose trailing 5-generation mean group performance reaches 95% of the rise from generations 0-4 to the last 10% of the run.\n"
    );
    let _ = writeln!(out, "## Arena snapshots, trial 0, final generation\n");
    for (setting, _) in by_setting(cfg, results) {
        let _ = writeln!(out, "![{setting}]({figures}/snapshots_{setting}.png)\n");
    }
    out
}

/// The top-level `report.md` of a reproduction: each experiment's table,
/// linked to its own report. `wall_s` is NaN when unknown (a redraw).
pub fn summary_report(runs: &[(ExperimentConfig, Vec<TrialResult>)], wall_s: f64) -> String {
    let mut out = String::from("# Reproduction of \"Evolving Collective Behaviours in Simulated Kilobots\"\n\n");
    if wall_s.is_finite() {
        let _ = writeln!(out, "Wall time of the whole run: {wall_s:.0} s.\n");
    }
    for (cfg, results) in runs {
        let _ = writeln!(out, "## [{}]({}/report.md): {}\n", cfg.name, cfg.name, cfg.description);
        let _ = writeln!(out, "![group performance]({}/figures/group_performance.png)\n", cfg.name);
        let _ = writeln!(out, "![behaviour]({}/figures/behaviour.png)\n", cfg.name);
        out.push_str(&final_table(cfg, results));
        out.push('\n');
        out.push_str(&interval_table(cfg, results));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convergence_by_hand() {
        // 0 for 10 generations, then 100 from generation 10 on: the trailing
        // mean of 5 first reaches 95 at generation 14.
        let curve: Vec<f64> = (0..50).map(|g| if g < 10 { 1.0 } else { 101.0 }).collect();
        assert_eq!(convergence_generation(&curve), Some(14));
        assert_eq!(convergence_generation(&[5.0; 40]), None);
        assert_eq!(mean_sd(&[1.0, 3.0]), (2.0, 2f64.sqrt()));
    }
}
