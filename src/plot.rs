//! Figures of a run, as SVG: per-generation curves, mean over trials with
//! the min-max spread as a band, one line per setting (paper figures 4, 6,
//! 7, 9, ...), plus the behavioural metrics the paper lacks.

use crate::evolve::{GenerationRecord, TrialResult};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// A per-generation quantity to draw.
struct Series {
    file: &'static str,
    title: &'static str,
    y_label: &'static str,
    value: fn(&GenerationRecord) -> f64,
}

const SERIES: [Series; 6] = [
    Series {
        file: "group_performance",
        title: "Group performance",
        y_label: "sum of fitness",
        value: |r| r.group_performance,
    },
    Series {
        file: "mean_left",
        title: "Mean evolved left motor speed",
        y_label: "left speed [0, 1]",
        value: |r| r.mean_left,
    },
    Series {
        file: "mean_right",
        title: "Mean evolved right motor speed",
        y_label: "right speed [0, 1]",
        value: |r| r.mean_right,
    },
    Series {
        file: "phototaxis_fraction",
        title: "Phototaxis fraction (end of evaluation)",
        y_label: "share of robots",
        value: |r| r.metrics.phototaxis_fraction,
    },
    Series {
        file: "largest_cluster_fraction",
        title: "Largest cluster share (end of evaluation)",
        y_label: "share of robots",
        value: |r| r.metrics.largest_cluster_fraction,
    },
    Series {
        file: "mean_light_distance",
        title: "Mean distance to the nearest light",
        y_label: "m",
        value: |r| r.metrics.mean_light_distance_m,
    },
];

/// Per setting and generation: (mean, min, max) over trials.
fn summarise(
    results: &[TrialResult],
    value: fn(&GenerationRecord) -> f64,
) -> BTreeMap<String, Vec<(f64, f64, f64)>> {
    let mut by_setting: BTreeMap<String, Vec<Vec<f64>>> = BTreeMap::new();
    for r in results {
        let rows = by_setting.entry(r.setting.clone()).or_default();
        for g in &r.generations {
            if rows.len() <= g.generation {
                rows.resize(g.generation + 1, Vec::new());
            }
            rows[g.generation].push(value(g));
        }
    }
    by_setting
        .into_iter()
        .map(|(s, rows)| {
            let stats = rows
                .iter()
                .map(|v| {
                    let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
                    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    (mean, lo, hi)
                })
                .collect();
            (s, stats)
        })
        .collect()
}

/// Draws every figure into `dir` (created if needed).
pub fn draw_all(
    dir: &Path,
    results: &[TrialResult],
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    std::fs::create_dir_all(dir)?;
    for s in &SERIES {
        draw(
            &dir.join(format!("{}.svg", s.file)),
            s,
            &summarise(results, s.value),
        )?;
    }
    Ok(())
}

fn draw(
    path: &Path,
    s: &Series,
    data: &BTreeMap<String, Vec<(f64, f64, f64)>>,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let gens = data.values().map(|v| v.len()).max().unwrap_or(1).max(2);
    let finite = data
        .values()
        .flatten()
        .flat_map(|&(_, lo, hi)| [lo, hi])
        .filter(|v| v.is_finite());
    let (mut lo, mut hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        hi = lo + 1.0;
    }
    let pad = 0.05 * (hi - lo);
    let root = SVGBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(s.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..(gens - 1) as f64, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc("generation")
        .y_desc(s.y_label)
        .draw()?;
    for (i, (setting, stats)) in data.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let band: Vec<(f64, f64)> = stats
            .iter()
            .enumerate()
            .map(|(g, v)| (g as f64, v.2))
            .chain(stats.iter().enumerate().rev().map(|(g, v)| (g as f64, v.1)))
            .collect();
        chart.draw_series(std::iter::once(Polygon::new(band, color.mix(0.15))))?;
        chart
            .draw_series(LineSeries::new(
                stats.iter().enumerate().map(|(g, v)| (g as f64, v.0)),
                color.stroke_width(2),
            ))?
            .label(setting.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
