//! `kilobots sensitivity`: the sensitivity tables of a study that changes
//! one choice of the model at a time. Each run is a variant; within it every
//! setting is tested against its blind control (the same GA, budget and
//! trial seeds without a light term), and every variant against the first
//! run (the model as specified), setting by setting. Only `generations.csv`
//! is read, so the tables regenerate from a study's committed data.

use crate::report::by_setting;
use crate::stats::{self, MeanInterval, TestOutcome};
use kilobot_controller::{LightTerm, Task};
use kilobot_evolve::{ExperimentConfig, GenerationRecord, Setting, TrialResult};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Generations at the end of a trial whose mean is the trial's value: one
/// generation's evaluation is a single noisy placement.
pub const LAST_GENERATIONS: usize = 10;

/// One variant of the study: a label, its config and its trials.
pub struct Variant {
    pub label: String,
    pub cfg: ExperimentConfig,
    pub results: Vec<TrialResult>,
}

/// The blind control of `setting`: B with the same D and M letters; `None`
/// for a setting that is blind already.
pub fn blind_control(setting: &Setting) -> Option<Setting> {
    (setting.light != LightTerm::Blind).then_some(Setting { light: LightTerm::Blind, ..*setting })
}

/// A trial's mean of `f` over its last [`LAST_GENERATIONS`] generations.
fn tail_mean(t: &TrialResult, f: impl Fn(&GenerationRecord) -> f64) -> f64 {
    let tail = &t.generations[t.generations.len().saturating_sub(LAST_GENERATIONS)..];
    tail.iter().map(f).sum::<f64>() / tail.len().max(1) as f64
}

/// The mean of `f` over every trial's first [`LAST_GENERATIONS`]
/// generations of `setting` (random LUTs at generation 0: the start).
fn start_mean(v: &Variant, setting: &Setting, f: impl Fn(&GenerationRecord) -> f64) -> f64 {
    let head: Vec<f64> = v
        .results
        .iter()
        .filter(|t| t.setting == *setting)
        .flat_map(|t| t.generations.iter().take(LAST_GENERATIONS).map(&f))
        .collect();
    head.iter().sum::<f64>() / head.len().max(1) as f64
}

/// Each setting's trials as (trial seed, value of `f`), in the config's setting order.
type Values = Vec<(Setting, Vec<(u64, f64)>)>;

fn values(v: &Variant, f: impl Fn(&GenerationRecord) -> f64 + Copy) -> Values {
    by_setting(&v.cfg, &v.results)
        .into_iter()
        .map(|(s, trials)| (s, trials.iter().map(|t| (t.trial_seed, tail_mean(t, f))).collect()))
        .collect()
}

fn of<'a>(values: &'a Values, s: &Setting) -> Option<&'a [(u64, f64)]> {
    values.iter().find(|(x, _)| x == s).map(|(_, v)| &v[..])
}

fn plain(v: &[(u64, f64)]) -> Vec<f64> {
    v.iter().map(|p| p.1).collect()
}

/// Wilcoxon signed-rank on the pairs of equal trial seed when both sides
/// ran the same seeds, Mann-Whitney U otherwise.
fn test(a: &[(u64, f64)], b: &[(u64, f64)]) -> TestOutcome {
    match stats::paired_by_key(a, b) {
        Some((x, y)) => stats::wilcoxon_signed_rank(&x, &y),
        None => stats::mann_whitney_u(&plain(a), &plain(b)),
    }
}

fn test_name(t: &TestOutcome) -> String {
    let n = match t.test {
        stats::Test::WilcoxonSignedRank => format!("{} pairs", t.n.0),
        stats::Test::MannWhitneyU => format!("{} + {}", t.n.0, t.n.1),
    };
    let exact = if t.exact { ", exact" } else { "" };
    format!("{} ({n}{exact})", t.test.name())
}

/// The config keys (dotted paths) whose values differ between `base` and
/// `cfg`, as "key: base -> cfg", the name and description left out.
pub fn differences(base: &ExperimentConfig, cfg: &ExperimentConfig) -> Vec<String> {
    fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, String>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, v) in m {
                    let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    flatten(&key, v, out);
                }
            }
            other => {
                out.insert(prefix.to_string(), other.to_string());
            }
        }
    }
    let flat = |c: &ExperimentConfig| {
        let mut out = BTreeMap::new();
        flatten("", &serde_json::to_value(c).expect("a config serialises"), &mut out);
        out.remove("name");
        out.remove("description");
        out
    };
    let (a, b) = (flat(base), flat(cfg));
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| {
            let show = |m: &BTreeMap<String, String>| m.get(k).cloned().unwrap_or_else(|| "(unset)".into());
            format!("{k}: {} -> {}", show(&a), show(&b))
        })
        .collect()
}

/// What the share counts under the experiment's task.
fn share_meaning(cfg: &ExperimentConfig) -> String {
    match cfg.task {
        Task::Positive => format!("within {} m of the nearest light that is on", cfg.metrics.near_light_m),
        Task::Negative => format!("farther than {} m from the nearest light that is on", cfg.metrics.far_light_m),
    }
}

/// Draws `stem.{png,svg}`: each setting's share per variant, mean and 95%
/// bootstrap interval.
pub fn draw(stem: &std::path::Path, variants: &[Variant]) -> Result<(), crate::plot::PlotError> {
    let shares: Vec<Values> = variants.iter().map(|v| values(v, |g| g.metrics.phototaxis_fraction)).collect();
    let categories: Vec<String> = variants.iter().map(|v| v.label.clone()).collect();
    let series: Vec<crate::plot::IntervalSeries> = shares[0]
        .iter()
        .map(|(s, _)| (s.to_string(), shares.iter().map(|vals| of(vals, s).map(interval)).collect()))
        .collect();
    let cfg = &variants[0].cfg;
    let title = format!("{}: share of robots {}", cfg.name, share_meaning(cfg));
    crate::plot::draw_intervals(stem, &title, "share of robots", &categories, &series)
}

/// The text of the sensitivity tables of `variants` (the first is the model
/// as specified, which the others are tested against); `figure` names the
/// figure of [`draw`] to show, if any.
pub fn sensitivity(variants: &[Variant], figure: Option<&str>) -> String {
    let base = &variants[0];
    let mut md = format!("# {}: sensitivity of the paper's GA\n\n", base.cfg.name);
    if let Some(figure) = figure {
        let _ = writeln!(md, "![the share per variant]({figure})\n");
    }
    let _ = writeln!(
        md,
        "Generated by `kilobots sensitivity` from each run's `generations.csv`. A trial's value is the mean of its last {LAST_GENERATIONS} generations' own evaluations (*at the start*: the mean of the first {LAST_GENERATIONS}, random LUTs at generation 0, over all trials); the *share* is the share of robots {} at the end of an evaluation. Means over trials with 95% bootstrap intervals ({} resamples); tests two-sided, Wilcoxon signed-rank where both sides ran the same trial seeds, Mann-Whitney U otherwise; p Holm-corrected over the tests of one run in one table (each run is its own question: does the claim hold under this variant?); effect: the rank-biserial correlation (positive: the first side higher).\n",
        share_meaning(&base.cfg),
        stats::BOOTSTRAP_RESAMPLES
    );
    md.push_str("## Runs\n\n| run | trials per setting | what differs from the first run |\n|---|---|---|\n");
    for v in variants {
        let trials = by_setting(&v.cfg, &v.results).first().map_or(0, |(_, t)| t.len());
        let diff = differences(&base.cfg, &v.cfg);
        let diff = if diff.is_empty() { "(the model as specified)".to_string() } else { diff.join("; ") };
        let _ = writeln!(md, "| {} | {trials} | {diff} |", v.label);
    }
    let shares: Vec<Values> = variants.iter().map(|v| values(v, |g| g.metrics.phototaxis_fraction)).collect();
    let performance: Vec<Values> = variants.iter().map(|v| values(v, |g| g.group_performance)).collect();

    md.push_str("\n## Each setting against its blind control\n\n");
    let mut rows = Vec::new();
    for (v, share) in variants.iter().zip(&shares) {
        for (s, mine) in share {
            let Some(blind) = blind_control(s) else { continue };
            if let Some(theirs) = of(share, &blind) {
                rows.push((v.label.as_str(), *s, mine.clone(), blind, theirs.to_vec()));
            }
        }
    }
    table(
        &mut md,
        "| run | setting | share at the start | share | blind control | its share |",
        rows.iter().map(|(label, s, mine, blind, theirs)| {
            let v = variants.iter().find(|v| v.label == *label).expect("a row's run is a variant");
            (
                *label,
                format!(
                    "| {label} | {s} | {:.3} | {} | {blind} | {} |",
                    start_mean(v, s, |g| g.metrics.phototaxis_fraction),
                    interval(mine).show(3),
                    interval(theirs).show(3)
                ),
                test(mine, theirs),
                mean(mine) - mean(theirs),
            )
        }),
        3,
    );

    md.push_str("\n## Each variant against the first run, setting by setting: the share\n\n");
    let against = |values: &[Values], digits: usize, md: &mut String| {
        let mut rows = Vec::new();
        for (v, vals) in variants.iter().zip(values).skip(1) {
            for (s, mine) in vals {
                if let Some(theirs) = of(&values[0], s) {
                    rows.push((v.label.as_str(), *s, mine.clone(), theirs.to_vec()));
                }
            }
        }
        table(
            md,
            &format!("| run | setting | value | {} |", base.label),
            rows.iter().map(|(label, s, mine, theirs)| {
                (
                    *label,
                    format!("| {label} | {s} | {} | {} |", interval(mine).show(digits), interval(theirs).show(digits)),
                    test(mine, theirs),
                    mean(mine) - mean(theirs),
                )
            }),
            digits,
        );
    };
    against(&shares, 3, &mut md);

    md.push_str("\n## Motor speeds and spin\n\nThe population's mean left and right motor speeds over the ten rows (the paper's figures of evolved motor speeds); speed their mean, spin left - right (positive: the left motor faster, a clockwise turn; negative: the right faster, anticlockwise), tested against zero (left against right in each trial).\n\n");
    let mut rows = Vec::new();
    for v in variants {
        let left = values(v, |g| g.mean_left);
        let right = values(v, |g| g.mean_right);
        for ((s, l), (_, r)) in left.into_iter().zip(right) {
            rows.push((v.label.as_str(), s, l, r));
        }
    }
    table(
        &mut md,
        "| run | setting | left | right | speed |",
        rows.iter().map(|(label, s, l, r)| {
            let speed: Vec<(u64, f64)> = l.iter().zip(r).map(|(a, b)| (a.0, (a.1 + b.1) / 2.0)).collect();
            (
                *label,
                format!(
                    "| {label} | {s} | {} | {} | {} |",
                    interval(l).show(3),
                    interval(r).show(3),
                    interval(&speed).show(3)
                ),
                test(l, r),
                mean(l) - mean(r),
            )
        }),
        3,
    );

    md.push_str("\n## Group performance of each setting\n\nThe sum of the robots' fitness (MODEL.md §6), mean over trials with its interval; it is on another scale in every variant that changes the fitness or the index, and between D and sum settings.\n\n| run |");
    let settings: Vec<Setting> = shares[0].iter().map(|(s, _)| *s).collect();
    for s in &settings {
        let _ = write!(md, " {s} |");
    }
    md.push_str("\n|---|");
    md.push_str(&"---|".repeat(settings.len()));
    md.push('\n');
    for (v, vals) in variants.iter().zip(&performance) {
        let _ = write!(md, "| {} |", v.label);
        for s in &settings {
            match of(vals, s) {
                Some(x) => {
                    let _ = write!(md, " {} |", interval(x).show(0));
                }
                None => md.push_str(" |"),
            }
        }
        md.push('\n');
    }
    md
}

fn mean(v: &[(u64, f64)]) -> f64 {
    v.iter().map(|p| p.1).sum::<f64>() / v.len() as f64
}

fn interval(v: &[(u64, f64)]) -> MeanInterval {
    stats::bootstrap_mean(&plain(v))
}

/// Writes a table whose rows are (run, leading cells, test, difference of
/// means), adding the test's columns with the p-values Holm-corrected over
/// the rows of the same run: each run asks its own question (does the
/// claim hold under this variant?), and one family over every run would
/// put even the smallest exact p of 10 pairs, 0.002, above 0.05.
fn table<'a>(
    md: &mut String,
    head: &str,
    rows: impl Iterator<Item = (&'a str, String, TestOutcome, f64)>,
    digits: usize,
) {
    let rows: Vec<(&str, String, TestOutcome, f64)> = rows.collect();
    if rows.is_empty() {
        md.push_str("(no pair of runs or settings to test)\n");
        return;
    }
    let columns = head.matches('|').count() - 1;
    let _ = writeln!(md, "{head} difference | test | p | p (Holm) | effect |");
    let _ = writeln!(md, "|{}", "---|".repeat(columns + 5));
    let mut holm = vec![f64::NAN; rows.len()];
    for run in rows.iter().map(|r| r.0) {
        let family: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].0 == run).collect();
        let adjusted = stats::holm(&family.iter().map(|&i| rows[i].2.p).collect::<Vec<_>>());
        for (i, p) in family.into_iter().zip(adjusted) {
            holm[i] = p;
        }
    }
    for ((_, cells, t, difference), adjusted) in rows.iter().zip(holm) {
        let _ = writeln!(
            md,
            "{cells} {difference:+.digits$} | {} | {} | {} | {:+.2} |",
            test_name(t),
            stats::show_p(t.p),
            stats::show_p(adjusted),
            t.effect
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blind_control_keeps_the_d_and_m_letters() {
        for (s, b) in [("O", "B"), ("NM", "BM"), ("ODM", "BDM"), ("ND", "BD")] {
            assert_eq!(blind_control(&s.parse().unwrap()), Some(b.parse().unwrap()));
        }
        assert_eq!(blind_control(&"BDM".parse().unwrap()), None);
    }

    #[test]
    fn differences_name_the_changed_keys() {
        let a = ExperimentConfig::load("exp1a").unwrap();
        let mut b = a.clone();
        b.fitness.alpha = 1.0;
        b.name = "other".into();
        assert_eq!(differences(&a, &b), vec!["fitness.alpha: 3.0 -> 1.0".to_string()]);
        assert!(differences(&a, &a).is_empty());
    }
}
