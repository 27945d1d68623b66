//! Figures of a run, each as PNG and SVG: per-generation curves (mean over
//! trials, min-max band, one line per setting: paper figures 4, 7, 10, 13),
//! evolved motor speeds (figures 6, 9, 12, 15), the behavioural metrics the
//! paper lacks, and arena snapshots of a final-generation evaluation
//! (figures 5, 8, 11, 14).

use crate::snapshot::Frame;
use kilobot_evolve::{GenerationRecord, Setting, TrialResult};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// A drawing error, as text.
/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// plotters refused (its backends' errors borrow the drawing, so only their text is kept).
    #[error("drawing: {0}")]
    Draw(String),
    #[error("writing a figure: {0}")]
    Io(#[from] std::io::Error),
}

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Per setting, per generation: (mean, min, max) over trials.
pub type Summary = BTreeMap<String, Vec<(f64, f64, f64)>>;

/// Summarises one per-generation quantity over trials, per setting.
pub fn summarise(results: &[TrialResult], value: impl Fn(&GenerationRecord) -> f64) -> Summary {
    summarise_labelled(results.iter().map(|r| (r.setting.to_string(), r)), value)
}

/// As [`summarise`], the trials grouped by the label given with each
/// (lines are drawn in the labels' sorted order).
fn summarise_labelled<'a>(
    results: impl Iterator<Item = (String, &'a TrialResult)>,
    value: impl Fn(&GenerationRecord) -> f64,
) -> Summary {
    let mut by_setting: BTreeMap<String, Vec<Vec<f64>>> = BTreeMap::new();
    for (label, r) in results {
        let rows = by_setting.entry(label).or_default();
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

/// Something drawable on any plotters backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>;
}

/// Writes `stem.png` and `stem.svg`.
fn save(stem: &Path, fig: &impl Figure) -> Result<(), PlotError> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root)?;
        root.present().map_err(err)?;
    }
    let root = SVGBackend::new(&svg, fig.size()).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    fig.draw(&root)?;
    root.present().map_err(err)
}

fn setting_color(i: usize) -> RGBColor {
    const COLORS: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    COLORS[i % COLORS.len()]
}

/// A generation axis label: the generation, or nothing between two of them.
fn generation_label(g: f64) -> String {
    if (g - g.round()).abs() < 1e-9 { format!("{}", g.round() as i64) } else { String::new() }
}

/// A value axis label as a reader writes it: 1.6 M, 25 k, 0.35, 12.
fn readable(v: f64) -> String {
    let trim = |s: String| if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    match v.abs() {
        a if a >= 1e6 => format!("{} M", trim(format!("{:.2}", v / 1e6))),
        a if a >= 1e4 => format!("{} k", trim(format!("{:.1}", v / 1e3))),
        a if a >= 100.0 => format!("{v:.0}"),
        0.0 => "0".into(),
        _ => trim(format!("{v:.3}")),
    }
}

/// One panel of per-generation curves.
struct Curves<'a> {
    title: String,
    y_label: &'a str,
    data: &'a Summary,
    y_range: Option<(f64, f64)>,
}

/// A panel of a share of robots, on a fixed 0-to-1 axis.
fn share(title: String, data: &Summary) -> Curves<'_> {
    Curves { title, y_label: "share of robots", data, y_range: Some((0.0, 1.0)) }
}

impl Curves<'_> {
    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let gens = self.data.values().map(|v| v.len()).max().unwrap_or(1).max(2);
        let (lo, hi) = self.y_range.unwrap_or_else(|| {
            let finite = self.data.values().flatten().flat_map(|&(_, lo, hi)| [lo, hi]).filter(|v| v.is_finite());
            let (mut lo, mut hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            if !lo.is_finite() {
                (lo, hi) = (0.0, 1.0);
            }
            if hi - lo < 1e-9 {
                hi = lo + 1.0;
            }
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        });
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(65)
            .build_cartesian_2d(0f64..(gens - 1) as f64, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .x_desc("generation")
            .y_desc(self.y_label)
            .x_label_formatter(&|g| generation_label(*g))
            .y_label_formatter(&|v| readable(*v))
            .draw()
            .map_err(err)?;
        for (i, (setting, stats)) in self.data.iter().enumerate() {
            let color = setting_color(i);
            let band: Vec<(f64, f64)> = stats
                .iter()
                .enumerate()
                .map(|(g, v)| (g as f64, v.2))
                .chain(stats.iter().enumerate().rev().map(|(g, v)| (g as f64, v.1)))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(band, color.mix(0.12)))).map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    stats.iter().enumerate().map(|(g, v)| (g as f64, v.0)),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(setting.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        Ok(())
    }
}

/// Panels side by side.
struct Panels<'a>(Vec<Curves<'a>>);

impl Figure for Panels<'_> {
    fn size(&self) -> (u32, u32) {
        (560 * self.0.len() as u32, 420)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let areas = root.split_evenly((1, self.0.len()));
        for (panel, area) in self.0.iter().zip(&areas) {
            panel.draw_on(area)?;
        }
        Ok(())
    }
}

/// Arena snapshots of one evaluation, one panel per captured tick.
struct Snapshots<'a> {
    title: String,
    frames: &'a [Frame],
    arena_m: f64,
    radius_m: f64,
}

impl Figure for Snapshots<'_> {
    fn size(&self) -> (u32, u32) {
        (330 * self.frames.len().max(1) as u32, 370)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let (title_area, body) = root.split_vertically(30);
        title_area.titled(&self.title, ("sans-serif", 18)).map_err(err)?;
        let areas = body.split_evenly((1, self.frames.len().max(1)));
        for (frame, area) in self.frames.iter().zip(&areas) {
            draw_frame(area, frame, self.arena_m, self.radius_m)?;
        }
        Ok(())
    }
}

/// Draws the arena at one frame: lights (yellow on, grey ring off), robots
/// coloured by cluster (grey when alone) with a heading tick.
fn draw_frame<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
    arena_m: f64,
    radius_m: f64,
) -> Result<(), PlotError> {
    let h = arena_m / 2.0;
    let mut chart = ChartBuilder::on(area)
        .caption(format!("tick {}", frame.tick), ("sans-serif", 15))
        .margin(8)
        .build_cartesian_2d(-h..h, -h..h)
        .map_err(err)?;
    chart.plotting_area().fill(&RGBColor(245, 245, 245)).map_err(err)?;
    let px_per_m = area.dim_in_pixel().0.saturating_sub(16) as f64 / arena_m;
    for l in &frame.lights {
        let style = if l.on { RGBColor(255, 200, 0).filled() } else { RGBColor(120, 120, 120).stroke_width(2) };
        chart.draw_series(std::iter::once(Circle::new((l.x, l.y), 9, style))).map_err(err)?;
    }
    let r_px = ((radius_m * px_per_m).round() as i32).max(2);
    let mut sizes = vec![0usize; frame.clusters.len() + 1];
    for &c in &frame.clusters {
        sizes[c] += 1;
    }
    for (p, &c) in frame.poses.iter().zip(&frame.clusters) {
        let color = if sizes[c] == 1 { RGBColor(150, 150, 150) } else { setting_color(c) };
        chart.draw_series(std::iter::once(Circle::new((p.x, p.y), r_px, color.filled()))).map_err(err)?;
        let tip = (p.x + radius_m * p.theta.cos(), p.y + radius_m * p.theta.sin());
        chart
            .draw_series(std::iter::once(PathElement::new(vec![(p.x, p.y), tip], BLACK.stroke_width(1))))
            .map_err(err)?;
    }
    Ok(())
}

/// Writes an animated GIF of `frames`, `delay_ms` per frame.
pub fn render_gif(path: &Path, frames: &[Frame], arena_m: f64, radius_m: f64, delay_ms: u32) -> Result<(), PlotError> {
    let root = BitMapBackend::gif(path, (420, 440), delay_ms).map_err(err)?.into_drawing_area();
    for frame in frames {
        root.fill(&WHITE).map_err(err)?;
        draw_frame(&root, frame, arena_m, radius_m)?;
        root.present().map_err(err)?;
    }
    Ok(())
}

/// Draws every per-generation figure of `results` into `dir`.
pub fn draw_curves(dir: &Path, title: &str, results: &[TrialResult]) -> Result<(), PlotError> {
    std::fs::create_dir_all(dir)?;
    let group = summarise(results, |r| r.group_performance);
    save(
        &dir.join("group_performance"),
        &Panels(vec![Curves {
            title: format!("{title}: group performance"),
            y_label: "sum of fitness",
            data: &group,
            y_range: None,
        }]),
    )?;
    let (left, right) = (summarise(results, |r| r.mean_left), summarise(results, |r| r.mean_right));
    save(
        &dir.join("motor_speeds"),
        &Panels(vec![
            Curves { title: format!("{title}: mean left motor"), y_label: "speed [0, 1]", data: &left, y_range: None },
            Curves {
                title: format!("{title}: mean right motor"),
                y_label: "speed [0, 1]",
                data: &right,
                y_range: None,
            },
        ]),
    )?;
    let photo = summarise(results, |r| r.metrics.phototaxis_fraction);
    let cluster = summarise(results, |r| r.metrics.largest_cluster_fraction);
    let dist = summarise(results, |r| r.metrics.mean_light_distance_m);
    save(
        &dir.join("behaviour"),
        &Panels(vec![
            share("phototaxis fraction".into(), &photo),
            share("largest cluster".into(), &cluster),
            Curves { title: "distance to the light".into(), y_label: "m", data: &dist, y_range: None },
        ]),
    )
}

/// Draws the snapshot figure `dir/snapshots_<setting>.{png,svg}`.
pub fn draw_snapshots(
    dir: &Path,
    title: &str,
    setting: Setting,
    frames: &[Frame],
    arena_m: f64,
    radius_m: f64,
) -> Result<(), PlotError> {
    std::fs::create_dir_all(dir)?;
    save(
        &dir.join(format!("snapshots_{setting}")),
        &Snapshots {
            title: format!("{title}, setting {setting}: final generation, trial 0"),
            frames,
            arena_m,
            radius_m,
        },
    )
}

/// Draws `dir/comparison.{png,svg}`: phototaxis fraction, largest cluster
/// and group performance per generation, one line per run (labelled
/// `"{i} {label}"`, in the order given), every setting of a run together.
pub fn draw_comparison(dir: &Path, title: &str, runs: &[(&str, &[TrialResult])]) -> Result<(), PlotError> {
    std::fs::create_dir_all(dir)?;
    let labelled =
        || runs.iter().enumerate().flat_map(|(i, (label, rs))| rs.iter().map(move |r| (format!("{i} {label}"), r)));
    let photo = summarise_labelled(labelled(), |r| r.metrics.phototaxis_fraction);
    let cluster = summarise_labelled(labelled(), |r| r.metrics.largest_cluster_fraction);
    let group = summarise_labelled(labelled(), |r| r.mean_fitness);
    save(
        &dir.join("comparison"),
        &Panels(vec![
            share(format!("{title}: phototaxis fraction"), &photo),
            share("largest cluster".into(), &cluster),
            Curves { title: "mean individual fitness".into(), y_label: "fitness", data: &group, y_range: None },
        ]),
    )
}

/// One series of a [`draw_intervals`] figure: a label and, per category,
/// a mean with its interval (`None` where the category lacks it).
pub type IntervalSeries = (String, Vec<Option<crate::stats::MeanInterval>>);

/// Means with their intervals per category (a variant of a study), one
/// colour per series, the series side by side within a category.
struct Intervals<'a> {
    title: String,
    y_label: &'a str,
    categories: &'a [String],
    series: &'a [IntervalSeries],
}

impl Figure for Intervals<'_> {
    fn size(&self) -> (u32, u32) {
        (160 * self.categories.len().max(3) as u32 + 200, 460)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let n = self.categories.len().max(1);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(65)
            .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..1f64)
            .map_err(err)?;
        let names = self.categories;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .disable_x_mesh()
            .x_labels(n * 4 + 1)
            .x_label_formatter(&|x| {
                let i = x.round();
                let on_category = (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len();
                if on_category { names[i as usize].clone() } else { String::new() }
            })
            .y_desc(self.y_label)
            .y_label_formatter(&|v| readable(*v))
            .draw()
            .map_err(err)?;
        let width = 0.8 / self.series.len().max(1) as f64;
        for (j, (label, values)) in self.series.iter().enumerate() {
            let color = setting_color(j);
            let at = |i: usize| i as f64 - 0.4 + width * (j as f64 + 0.5);
            let points: Vec<(f64, crate::stats::MeanInterval)> =
                values.iter().enumerate().filter_map(|(i, v)| v.map(|v| (at(i), v))).collect();
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|(x, v)| PathElement::new(vec![(*x, v.low), (*x, v.high)], color.stroke_width(2))),
                )
                .map_err(err)?;
            chart
                .draw_series(points.iter().map(|(x, v)| Circle::new((*x, v.mean), 4, color.filled())))
                .map_err(err)?
                .label(label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
        }
        // The legend where the points are not: below them when most are high.
        let means: Vec<f64> = self.series.iter().flat_map(|(_, v)| v.iter().flatten().map(|m| m.mean)).collect();
        let high = means.iter().sum::<f64>() > 0.5 * means.len() as f64;
        chart
            .configure_series_labels()
            .position(if high { SeriesLabelPosition::LowerRight } else { SeriesLabelPosition::UpperRight })
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        Ok(())
    }
}

/// Draws `stem.{png,svg}`: per category, each series' mean and 95% interval
/// of a share (on a 0-to-1 axis).
pub fn draw_intervals(
    stem: &Path,
    title: &str,
    y_label: &str,
    categories: &[String],
    series: &[IntervalSeries],
) -> Result<(), PlotError> {
    if let Some(dir) = stem.parent() {
        std::fs::create_dir_all(dir)?;
    }
    save(stem, &Intervals { title: title.to_string(), y_label, categories, series })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_labels_read_as_a_paper_prints_them() {
        assert_eq!(generation_label(20.0), "20");
        assert_eq!(generation_label(20.5), "");
        assert_eq!(readable(1_600_000.0), "1.6 M");
        assert_eq!(readable(25_000.0), "25 k");
        assert_eq!(readable(2188.4), "2188");
        assert_eq!(readable(0.35), "0.35");
        assert_eq!(readable(12.0), "12");
        assert_eq!(readable(-0.125), "-0.125");
        assert_eq!(readable(0.0), "0");
    }
}
