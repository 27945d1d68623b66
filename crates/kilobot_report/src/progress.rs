//! Progress on the terminal while a run goes: indicatif bars on a
//! terminal, a plain line per finished trial otherwise (per finished
//! generation for a slice of a run, a cluster job's log); and the closing
//! summary of the final generation per setting.

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use kilobot_evolve::{GenerationRecord, Progress, Slice, TrialResult};
use std::io::IsTerminal;
use std::sync::Mutex;

/// Final-generation means per setting, on stdout.
pub fn summary(results: &[TrialResult]) {
    println!("setting  first_group_perf  last_group_perf  last_phototaxis  last_largest_cluster");
    let mut settings: Vec<kilobot_evolve::Setting> = results.iter().map(|r| r.setting).collect();
    settings.dedup();
    for s in settings {
        let trials: Vec<&TrialResult> = results.iter().filter(|r| r.setting == s).collect();
        let mean = |f: &dyn Fn(&TrialResult) -> f64| trials.iter().map(|t| f(t)).sum::<f64>() / trials.len() as f64;
        let first = mean(&|t| t.generations[0].group_performance);
        let last = |t: &TrialResult| t.generations.last().cloned().expect("at least one generation");
        println!(
            "{:7}  {first:16.1}  {:15.1}  {:15.3}  {:20.3}",
            s.to_string(),
            mean(&|t| last(t).group_performance),
            mean(&|t| last(t).metrics.phototaxis_fraction),
            mean(&|t| last(t).metrics.largest_cluster_fraction)
        );
    }
}

/// Progress: indicatif bars on a terminal, a plain line per finished trial otherwise.
pub struct Bars {
    bars: Option<(MultiProgress, ProgressBar, ProgressBar)>,
    plain: bool,
    total: usize,
    generations: usize,
    done: Mutex<usize>,
    /// A slice's plain lines: one per generation, each starting with the slice.
    slice: Option<Slice>,
}

impl Bars {
    pub fn new(trials: usize, generations: usize, quiet: bool) -> Bars {
        let tty = std::io::stderr().is_terminal();
        let bars = (!quiet && tty).then(|| {
            let mp = MultiProgress::new();
            let style = |t: &str| ProgressStyle::with_template(t).expect("valid template").progress_chars("=> ");
            let tb = mp.add(ProgressBar::new(trials as u64));
            tb.set_style(style("trials      [{bar:40}] {pos}/{len} {msg}"));
            let gb = mp.add(ProgressBar::new((trials * generations) as u64));
            gb.set_style(style("generations [{bar:40}] {pos}/{len} {per_sec} eta {eta}"));
            (mp, tb, gb)
        });
        Bars { bars, plain: !quiet && !tty, total: trials, generations, done: Mutex::new(0), slice: None }
    }

    /// The progress of slice `slice` of a run: off a terminal, a line per
    /// finished generation, each naming the slice.
    pub fn of_slice(self, slice: Option<Slice>) -> Bars {
        Bars { slice, ..self }
    }

    /// What starts a plain line: the slice, if any.
    fn prefix(&self) -> String {
        self.slice.map_or(String::new(), |s| format!("slice {s}: "))
    }

    pub fn finish(&self) {
        if let Some((_, tb, gb)) = &self.bars {
            tb.finish();
            gb.finish();
        }
    }
}

impl Progress for Bars {
    fn generation_done(&self, record: &GenerationRecord) {
        if let Some((_, _, gb)) = &self.bars {
            gb.inc(1);
        } else if self.plain && self.slice.is_some() {
            eprintln!(
                "{}setting {} trial {} generation {}/{}: group performance {:.0}, phototaxis {:.2}",
                self.prefix(),
                record.setting,
                record.trial,
                record.generation + 1,
                self.generations,
                record.group_performance,
                record.metrics.phototaxis_fraction
            );
        }
    }

    fn trial_done(&self, r: &TrialResult) {
        let mut done = self.done.lock().unwrap_or_else(|e| e.into_inner());
        *done += 1;
        let (first, last) = (&r.generations[0], r.generations.last().expect("at least one generation"));
        let line = format!(
            "{}trial {}/{}: setting {} trial {} group performance {:.0} -> {:.0}, phototaxis {:.2}, largest cluster {:.2}",
            self.prefix(),
            *done,
            self.total,
            r.setting,
            r.trial,
            first.group_performance,
            last.group_performance,
            last.metrics.phototaxis_fraction,
            last.metrics.largest_cluster_fraction
        );
        if let Some((mp, tb, _)) = &self.bars {
            tb.inc(1);
            let _ = mp.println(line);
        } else if self.plain {
            eprintln!("{line}");
        }
    }
}
