//! The situation value and row index of MODEL.md §5 (paper eq. 2 and 3).

use crate::{LUT_ROWS, MAX_MESSAGES, Sensors};
use serde::{Deserialize, Serialize};

/// Which phototaxis the fitness rewards.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// posP: towards the light (Exp 1a, 2a, 2b).
    Positive,
    /// negP: away from the light (Exp 1b).
    Negative,
}

/// How the light deficit enters the situation value (the O / N / B letter of a setting).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightTerm {
    /// O: the deficit `1 - r` as the sensor gives it, in `[0, 1]`.
    Original,
    /// N: `100 (1 - r)`, in the same range as one distance.
    Normalised,
    /// B (beyond the paper): no light term at all, a blind control.
    Blind,
}

/// How neighbour distances are combined (the D letter of a setting).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistanceAggregate {
    Sum,
    Mean,
}

/// The distance term of a robot that hears no neighbour (MODEL.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Alone {
    /// The aggregate's largest value (`dist_max`: 400 for the sum of 4
    /// messages, 100 for the mean at the paper's range): being alone is the
    /// worst case under every aggregate, so sum and mean settings score on
    /// one scale. MODEL.md §5's default.
    #[default]
    Worst,
    /// The communication range (100 mm) under both aggregates, the first
    /// `range` reading: a lone robot falls in row 10 under the mean but in
    /// row 3 under the sum.
    Range,
}

impl std::str::FromStr for Alone {
    type Err = String;

    /// `worst` or `range`, as a config file spells them.
    fn from_str(s: &str) -> Result<Alone, String> {
        match s {
            "worst" => Ok(Alone::Worst),
            "range" => Ok(Alone::Range),
            _ => Err(format!("'{s}' is neither 'worst' nor 'range'")),
        }
    }
}

/// The light term of negP (beyond the paper: MODEL.md §5 has only the inverse).
///
/// Under MODEL.md §3's light model a robot never reads more than exp(-0.2) = 0.82
/// (the light hangs 0.1 m above the floor), so the inverse term stays in
/// [1.2, 5.5] with O and [0.012, 0.055] with N against a bin width of 20:
/// only a noisy reading clamped at 1 reaches its cap of 100. The linear
/// term spans the reachable readings instead, in the units of posP's term.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NegativeLight {
    /// `1 / max(light_term, 0.01)` (paper eq. 3, MODEL.md §5's default).
    #[default]
    Inverse,
    /// The reading itself as the penalty: `r` with O, `100 r` with N, in the
    /// range of posP's deficit term (bright is bad as dark is bad in posP).
    Linear,
}

impl std::str::FromStr for NegativeLight {
    type Err = String;

    /// `inverse` or `linear`, as a config file spells them.
    fn from_str(s: &str) -> Result<NegativeLight, String> {
        match s {
            "inverse" => Ok(NegativeLight::Inverse),
            "linear" => Ok(NegativeLight::Linear),
            _ => Err(format!("'{s}' is neither 'inverse' nor 'linear'")),
        }
    }
}

/// Which values getIndex's ten bins cover (beyond the paper, which does not
/// define getIndex; MODEL.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IndexBins {
    /// `[0, p_max]` (MODEL.md §5's default).
    #[default]
    Full,
    /// `[c, p_max]`, c the closest two robot centres can be (two radii):
    /// the lowest distance term bodies allow, so that row 1 is reachable
    /// under the mean too.
    Reachable,
}

impl IndexBins {
    /// Whether these are the default bins (a config leaves them unwritten).
    pub fn is_full(&self) -> bool {
        *self == IndexBins::Full
    }
}

impl std::str::FromStr for IndexBins {
    type Err = String;

    /// `full` or `reachable`, as a config file spells them.
    fn from_str(s: &str) -> Result<IndexBins, String> {
        match s {
            "full" => Ok(IndexBins::Full),
            "reachable" => Ok(IndexBins::Reachable),
            _ => Err(format!("'{s}' is neither 'full' nor 'reachable'")),
        }
    }
}

/// Everything needed to turn [`Sensors`] into a LUT row index.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SituationIndex {
    pub task: Task,
    pub light: LightTerm,
    pub distance: DistanceAggregate,
    /// The communication range in mm: the largest distance one message can carry.
    pub range_mm: f64,
    /// What the distance term is when no neighbour is heard.
    #[serde(default)]
    pub alone: Alone,
    /// How negP counts the light (posP ignores it).
    #[serde(default)]
    pub negative_light: NegativeLight,
    /// The value bin 1 starts from: 0 (MODEL.md §5), or with
    /// [`IndexBins::Reachable`] the closest two robot centres can be, in mm.
    /// Unwritten when 0, so that an index of the default bins serialises as
    /// it did before the option existed (and keeps its fingerprint).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lowest_value: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The inverse light term of negP is capped: `1 / max(light_term, FLOOR)`.
const NEG_LIGHT_FLOOR: f64 = 0.01;

impl SituationIndex {
    #[inline]
    fn light_term(&self, light_reading: f64) -> f64 {
        let deficit = 1.0 - light_reading;
        match self.light {
            LightTerm::Original => deficit,
            LightTerm::Normalised => 100.0 * deficit,
            LightTerm::Blind => 0.0,
        }
    }

    /// 1 (O), 100 (N) or 0 (B): the scale of the light term.
    #[inline]
    fn light_scale(&self) -> f64 {
        match self.light {
            LightTerm::Original => 1.0,
            LightTerm::Normalised => 100.0,
            LightTerm::Blind => 0.0,
        }
    }

    #[inline]
    fn distance_term(&self, sensors: &Sensors) -> f64 {
        let d = sensors.distances();
        if d.is_empty() {
            return match self.alone {
                Alone::Worst => self.dist_max(),
                Alone::Range => self.range_mm,
            };
        }
        let sum: f64 = d.iter().sum();
        match self.distance {
            DistanceAggregate::Sum => sum,
            DistanceAggregate::Mean => sum / d.len() as f64,
        }
    }

    /// The situation value p: posP or negP of MODEL.md §5.
    #[inline]
    pub fn value(&self, sensors: &Sensors) -> f64 {
        let dist = self.distance_term(sensors);
        let light = match (self.task, self.light) {
            (Task::Positive, _) => self.light_term(sensors.light),
            (Task::Negative, LightTerm::Blind) => 0.0,
            (Task::Negative, _) => match self.negative_light {
                NegativeLight::Inverse => 1.0 / self.light_term(sensors.light).max(NEG_LIGHT_FLOOR),
                NegativeLight::Linear => self.light_scale() * sensors.light,
            },
        };
        dist + light
    }

    /// The largest value the distance term can take: every message from the edge of the range.
    #[inline]
    pub fn dist_max(&self) -> f64 {
        match self.distance {
            DistanceAggregate::Sum => self.range_mm * MAX_MESSAGES as f64,
            DistanceAggregate::Mean => self.range_mm,
        }
    }

    /// The largest value p can take under this setting (the top of bin 10).
    #[inline]
    pub fn max_value(&self) -> f64 {
        let dist_max = self.dist_max();
        let light_max = match (self.task, self.light) {
            (_, LightTerm::Blind) => 0.0,
            (Task::Positive, LightTerm::Original) => 1.0,
            (Task::Positive, LightTerm::Normalised) => 100.0,
            (Task::Negative, _) => match self.negative_light {
                NegativeLight::Inverse => 1.0 / NEG_LIGHT_FLOOR,
                NegativeLight::Linear => self.light_scale(),
            },
        };
        dist_max + light_max
    }

    /// getIndex: the 1-based LUT row, `clamp(floor(10 (p - lo) / (p_max - lo)) + 1, 1, 10)`
    /// with lo the [`SituationIndex::lowest_value`] (0 by default).
    /// A NaN value maps to row 10 (the worst situation).
    #[inline]
    pub fn row(&self, sensors: &Sensors) -> usize {
        row_of_value(self.value(sensors) - self.lowest_value, self.max_value() - self.lowest_value)
    }

    /// [`SituationIndex::row`] with the setting's largest value worked out
    /// once, for a caller that indexes many readings (the simulator's
    /// fitness pass): the same row for every reading.
    #[inline]
    pub fn row_fn(&self) -> impl Fn(&Sensors) -> usize + '_ {
        let (lo, span) = (self.lowest_value, self.max_value() - self.lowest_value);
        move |sensors| row_of_value(self.value(sensors) - lo, span)
    }
}

/// getIndex on a value p counted from the bottom of bin 1 (`p - lo`, which
/// is p itself under the default bins: subtracting 0 changes no bit), with
/// `p_max` the width of all ten bins: `clamp(floor(10 p / p_max) + 1, 1, 10)`,
/// NaN to 10.
#[inline]
fn row_of_value(p: f64, p_max: f64) -> usize {
    let bin = LUT_ROWS as f64 * p / p_max;
    if bin.is_nan() {
        return LUT_ROWS;
    }
    // Bins below 0 (never from the simulator's readings) are row 1, bins 9
    // and above row 10, an infinite p included; in between truncation is
    // floor. Clamped before the cast, so a cast to i32 (a few instructions,
    // where one to usize takes a dozen) gives the same row.
    (bin.clamp(0.0, (LUT_ROWS - 1) as f64) as i32 as usize) + 1
}

#[cfg(test)]
mod tests {
    //! Index values worked out by hand from MODEL.md §5.
    use super::*;

    fn idx(task: Task, light: LightTerm, distance: DistanceAggregate) -> SituationIndex {
        SituationIndex {
            task,
            light,
            distance,
            range_mm: 100.0,
            alone: Alone::Worst,
            negative_light: NegativeLight::Inverse,
            lowest_value: 0.0,
        }
    }

    #[test]
    fn normalised_positive_sum() {
        // p = (30 + 40) + 100 (1 - 0.8) = 90; p_max = 4 * 100 + 100 = 500; floor(10 * 90 / 500) + 1 = 2
        let i = idx(Task::Positive, LightTerm::Normalised, DistanceAggregate::Sum);
        let s = Sensors::new(0.8, &[30.0, 40.0]);
        assert!((i.value(&s) - 90.0).abs() < 1e-9);
        assert_eq!(i.max_value(), 500.0);
        assert_eq!(i.row(&s), 2);
    }

    #[test]
    fn alone_is_the_worst_distance_of_either_aggregate() {
        // sum: distance term 400; p = 400 + (1 - 0.5) = 400.5; p_max = 401; 10 * 400.5 / 401 = 9.99 -> row 10
        let sum = idx(Task::Positive, LightTerm::Original, DistanceAggregate::Sum);
        let s = Sensors::alone(0.5);
        assert_eq!(sum.value(&s), 400.5);
        assert_eq!(sum.max_value(), 401.0);
        assert_eq!(sum.row(&s), 10);
        // mean: distance term 100; p = 100.5; p_max = 101 -> row 10 too
        let mean = idx(Task::Positive, LightTerm::Original, DistanceAggregate::Mean);
        assert_eq!(mean.value(&s), 100.5);
        assert_eq!(mean.row(&s), 10);
        // a lone robot is never better off than one with four neighbours at 80 mm (row 8 under the sum)
        assert!(sum.row(&s) > sum.row(&Sensors::new(0.5, &[80.0; 4])));
    }

    #[test]
    fn negative_light_linear_counts_the_reading_itself() {
        // two neighbours at 40 and 60 mm (mean 50), reading 0.3
        let s = Sensors::new(0.3, &[40.0, 60.0]);
        let inverse = idx(Task::Negative, LightTerm::Normalised, DistanceAggregate::Mean);
        // inverse: p = 50 + 1 / (100 * 0.7) = 50.0143; p_max = 100 + 100; 10 * 50.0143 / 200 = 2.5 -> row 3
        assert!((inverse.value(&s) - (50.0 + 1.0 / 70.0)).abs() < 1e-9);
        assert_eq!(inverse.row(&s), 3);
        // linear: p = 50 + 100 * 0.3 = 80; p_max = 100 + 100; 10 * 80 / 200 = 4 -> row 5
        let linear = SituationIndex { negative_light: NegativeLight::Linear, ..inverse };
        assert!((linear.value(&s) - 80.0).abs() < 1e-9);
        assert_eq!(linear.max_value(), 200.0);
        assert_eq!(linear.row(&s), 5);
        // right under the light (0.82) the linear term costs three rows more than far from it (0.24)
        let near = Sensors::new(0.82, &[40.0, 60.0]);
        let far = Sensors::new(0.24, &[40.0, 60.0]);
        assert_eq!((linear.row(&near), linear.row(&far)), (7, 4));
        assert_eq!((inverse.row(&near), inverse.row(&far)), (3, 3), "the inverse term cannot tell them apart");
        // O: p = 50 + 0.3; p_max = 100 + 1 -> floor(4.98) + 1 = 5
        let original = SituationIndex { light: LightTerm::Original, ..linear };
        assert_eq!(original.max_value(), 101.0);
        assert_eq!(original.row(&s), 5);
        // posP and the blind control do not depend on it
        for (task, light) in [(Task::Positive, LightTerm::Normalised), (Task::Negative, LightTerm::Blind)] {
            let a = idx(task, light, DistanceAggregate::Mean);
            let b = SituationIndex { negative_light: NegativeLight::Linear, ..a };
            assert_eq!((a.value(&s), a.max_value()), (b.value(&s), b.max_value()));
        }
        assert_eq!("linear".parse(), Ok(NegativeLight::Linear));
        assert!("log".parse::<NegativeLight>().unwrap_err().contains("'log'"));
    }

    #[test]
    fn alone_range_counts_the_range_under_both_aggregates() {
        // alone: range: distance term 100; p = 100.5; p_max = 401; 2.51 -> row 3 under the sum
        let sum =
            SituationIndex { alone: Alone::Range, ..idx(Task::Positive, LightTerm::Original, DistanceAggregate::Sum) };
        let s = Sensors::alone(0.5);
        assert_eq!(sum.value(&s), 100.5);
        assert_eq!(sum.row(&s), 3);
        let mean = SituationIndex { alone: Alone::Range, ..sum };
        let mean = SituationIndex { distance: DistanceAggregate::Mean, ..mean };
        assert_eq!(mean.row(&s), 10);
    }

    #[test]
    fn normalised_negative_mean() {
        // mean 60; light term 100 * 0.1 = 10, inverse 0.1; p = 60.1; p_max = 100 + 100; 3.005 -> row 4
        let i = idx(Task::Negative, LightTerm::Normalised, DistanceAggregate::Mean);
        let s = Sensors::new(0.9, &[50.0, 70.0]);
        assert!((i.value(&s) - 60.1).abs() < 1e-9);
        assert_eq!(i.max_value(), 200.0);
        assert_eq!(i.row(&s), 4);
    }

    #[test]
    fn negative_inverse_is_capped_at_100() {
        // deficit 0.005 is floored to 0.01, inverse 100; p = 33 + 100 = 133; p_max = 500; 2.66 -> row 3
        let i = idx(Task::Negative, LightTerm::Original, DistanceAggregate::Sum);
        let s = Sensors::new(0.995, &[33.0]);
        assert!((i.value(&s) - 133.0).abs() < 1e-9);
        assert_eq!(i.row(&s), 3);
    }

    #[test]
    fn worst_case_clamps_to_row_10_and_best_to_row_1() {
        let i = idx(Task::Positive, LightTerm::Normalised, DistanceAggregate::Sum);
        assert_eq!(i.row(&Sensors::new(0.0, &[100.0; 4])), 10); // p = p_max
        assert_eq!(i.row(&Sensors::new(1.0, &[0.0])), 1); // p = 0
        assert_eq!(i.row(&Sensors::new(f64::NAN, &[10.0])), 10);
    }

    #[test]
    fn an_infinite_value_is_row_10_not_a_wrapped_row_0() {
        // A foreign simulator's reading may carry an infinite distance.
        let i = idx(Task::Positive, LightTerm::Normalised, DistanceAggregate::Sum);
        assert_eq!(i.row(&Sensors::new(0.5, &[f64::INFINITY])), 10);
        assert_eq!(i.row(&Sensors::new(f64::NEG_INFINITY, &[10.0])), 10);
        assert_eq!(i.row(&Sensors::new(0.5, &[f64::NEG_INFINITY])), 1);
    }

    #[test]
    fn get_index_bins_every_value_from_below_zero_to_above_the_top() {
        // p_max 500: bins of 50, row k for p in [50 (k - 1), 50 k), row 10 from 450 on.
        for (p, row) in [(-1e300, 1), (-50.0, 1), (-0.0, 1), (0.0, 1), (49.999, 1), (50.0, 2), (449.999, 9)] {
            assert_eq!(row_of_value(p, 500.0), row, "p = {p}");
        }
        for p in [450.0, 500.0, 1e300, f64::INFINITY, f64::NAN] {
            assert_eq!(row_of_value(p, 500.0), LUT_ROWS, "p = {p}");
        }
    }

    #[test]
    fn blind_ignores_the_light() {
        // B, mean: p = 20 whatever the light; p_max = 100; floor(2) + 1 = 3
        for task in [Task::Positive, Task::Negative] {
            let i = idx(task, LightTerm::Blind, DistanceAggregate::Mean);
            assert_eq!(i.row(&Sensors::new(0.1, &[20.0])), 3);
            assert_eq!(i.row(&Sensors::new(0.9, &[20.0])), 3);
        }
    }

    #[test]
    fn reachable_bins_start_at_two_radii_so_row_1_is_reachable_under_the_mean() {
        // ND, posP, bins over [0, 200]: a mean of 33 mm and a deficit of 0.2
        // (p = 33 + 20 = 53) is row floor(2.65) + 1 = 3.
        let full = idx(Task::Positive, LightTerm::Normalised, DistanceAggregate::Mean);
        let s = Sensors::new(0.8, &[33.0, 33.0]);
        assert_eq!(full.row(&s), 3);
        // Bins over [33, 200]: 10 (53 - 33) / 167 = 1.198 -> row 2; touching
        // neighbours under a bright light (p = 33 + 1 = 34) -> row 1.
        let reachable = SituationIndex { lowest_value: 33.0, ..full };
        assert_eq!(reachable.row(&s), 2);
        assert_eq!(reachable.row(&Sensors::new(0.99, &[33.0])), 1);
        assert_eq!(full.row(&Sensors::new(0.99, &[33.0])), 2);
        // A noisy distance below two radii is still row 1; the top is unchanged.
        assert_eq!(reachable.row(&Sensors::new(1.0, &[31.0])), 1);
        assert_eq!(reachable.row(&Sensors::alone(0.0)), 10);
        let row = reachable.row_fn();
        for s in [s, Sensors::new(0.5, &[60.0, 70.0]), Sensors::alone(0.3)] {
            assert_eq!(row(&s), reachable.row(&s));
        }
    }

    #[test]
    fn default_bins_serialise_without_the_lowest_value() {
        let full = idx(Task::Positive, LightTerm::Normalised, DistanceAggregate::Mean);
        let json = serde_json::to_string(&full).unwrap();
        assert!(!json.contains("lowest_value"), "{json}");
        let reachable = SituationIndex { lowest_value: 33.0, ..full };
        let back: SituationIndex = serde_json::from_str(&serde_json::to_string(&reachable).unwrap()).unwrap();
        assert_eq!(back, reachable);
    }
}
