//! What a run produces, as data: one row of `generations.csv` per
//! generation ([`GenerationRecord`]), everything a trial produced
//! ([`TrialResult`]), and the CSV text itself.

use crate::setting::Setting;
use kilobot_ga::Genome;
use kilobot_sim::EvaluationMetrics;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Behavioural metrics averaged over the evaluations of one generation
/// (exactly one evaluation's metrics with the paper's setup).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeanMetrics {
    pub mean_light_distance_m: f64,
    pub phototaxis_fraction: f64,
    pub clusters: f64,
    pub largest_cluster_fraction: f64,
}

impl MeanMetrics {
    pub fn mean_of(all: &[EvaluationMetrics]) -> MeanMetrics {
        let n = all.len().max(1) as f64;
        let mut m = MeanMetrics::default();
        for e in all {
            m.mean_light_distance_m += e.mean_light_distance_m / n;
            m.phototaxis_fraction += e.phototaxis_fraction / n;
            m.clusters += e.clusters as f64 / n;
            m.largest_cluster_fraction += e.largest_cluster_fraction / n;
        }
        m
    }
}

/// One row of `generations.csv`: one generation of one trial of one setting.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationRecord {
    pub setting: Setting,
    pub trial: usize,
    pub generation: usize,
    /// Sum of the individual fitnesses.
    pub group_performance: f64,
    pub best_fitness: f64,
    pub mean_fitness: f64,
    /// Mean left motor speed over the population and the 10 rows.
    pub mean_left: f64,
    /// Mean right motor speed over the population and the 10 rows.
    pub mean_right: f64,
    #[serde(flatten)]
    pub metrics: MeanMetrics,
}

/// The header of `generations.csv`, in column order.
pub const CSV_HEADER: &str = "setting,trial,generation,group_performance,best_fitness,mean_fitness,mean_left,mean_right,mean_light_distance_m,phototaxis_fraction,clusters,largest_cluster_fraction";

/// `generations.csv`: the header, then one line per setting, trial and generation.
pub fn generations_csv(results: &[TrialResult]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for r in results {
        for g in &r.generations {
            let _ = writeln!(out, "{}", g.csv_line());
        }
    }
    out
}

impl GenerationRecord {
    /// The record as a CSV line (no newline). Floats use Rust's shortest
    /// round-trip form, so equal lines mean bit-equal values.
    pub fn csv_line(&self) -> String {
        let m = &self.metrics;
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.setting,
            self.trial,
            self.generation,
            self.group_performance,
            self.best_fitness,
            self.mean_fitness,
            self.mean_left,
            self.mean_right,
            m.mean_light_distance_m,
            m.phototaxis_fraction,
            m.clusters,
            m.largest_cluster_fraction,
        )
    }

    /// The record of a [`GenerationRecord::csv_line`], exactly (every float
    /// is written in its shortest round-trip form).
    pub fn from_csv_line(line: &str) -> Result<GenerationRecord, CsvError> {
        let bad = |why: &str| CsvError(format!("'{line}': {why}"));
        let fields: Vec<&str> = line.split(',').collect();
        let columns = CSV_HEADER.split(',').count();
        if fields.len() != columns {
            return Err(bad(&format!("{} fields, expected {columns}", fields.len())));
        }
        let float = |i: usize| fields[i].parse::<f64>().map_err(|_| bad(&format!("field {i} is not a number")));
        let int = |i: usize| fields[i].parse::<u64>().map_err(|_| bad(&format!("field {i} is not a count")));
        Ok(GenerationRecord {
            setting: fields[0].parse().map_err(|e: crate::setting::SettingError| bad(&e.to_string()))?,
            trial: int(1)? as usize,
            generation: int(2)? as usize,
            group_performance: float(3)?,
            best_fitness: float(4)?,
            mean_fitness: float(5)?,
            mean_left: float(6)?,
            mean_right: float(7)?,
            metrics: MeanMetrics {
                mean_light_distance_m: float(8)?,
                phototaxis_fraction: float(9)?,
                clusters: float(10)?,
                largest_cluster_fraction: float(11)?,
            },
        })
    }
}

/// A line that is not a row of `generations.csv`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("not a generations.csv row: {0}")]
pub struct CsvError(String);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_reads_back_bit_for_bit() {
        let r = GenerationRecord {
            setting: "NDM".parse().unwrap(),
            trial: 3,
            generation: 17,
            group_performance: 1234.5678901234567,
            best_fitness: f64::NEG_INFINITY,
            mean_fitness: 0.1 + 0.2,
            mean_left: 1e-300,
            mean_right: 0.5,
            metrics: MeanMetrics {
                mean_light_distance_m: f64::NAN,
                phototaxis_fraction: 0.0,
                clusters: 3.0,
                largest_cluster_fraction: 2.0 / 3.0,
            },
        };
        let back = GenerationRecord::from_csv_line(&r.csv_line()).unwrap();
        assert_eq!(back.csv_line(), r.csv_line());
        assert_eq!(back.group_performance.to_bits(), r.group_performance.to_bits());
        assert!(back.metrics.mean_light_distance_m.is_nan());
        assert!(GenerationRecord::from_csv_line("N,1,2").unwrap_err().to_string().contains("3 fields"));
        assert!(GenerationRecord::from_csv_line(&r.csv_line().replace("NDM", "Q")).is_err());
    }
}

/// Everything one trial produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    pub setting: Setting,
    pub trial: usize,
    pub trial_seed: u64,
    pub generations: Vec<GenerationRecord>,
    /// The last evaluated population, with the fitness it scored.
    pub final_population: Vec<Individual>,
    /// Every generation's population and fitness, for recording; not
    /// written to populations/ (empty when read back).
    #[serde(skip)]
    pub history: Vec<Vec<Individual>>,
    /// The arena snapshots of the final generation's shown evaluation, when
    /// they were captured as it ran (an in-process heterogeneous run); not
    /// written to populations/ (`None` when read back: a figure reruns it).
    #[serde(skip)]
    pub snapshots: Option<Vec<kilobot_sim::Frame>>,
}

/// One genome and the fitness it scored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    pub genes: Genome,
    pub fitness: f64,
}
