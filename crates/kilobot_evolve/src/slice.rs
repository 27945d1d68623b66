//! A share of a run's trials, for running one experiment as many jobs
//! (`kilobots evolve --trial-slice I/N` on a cluster, then `kilobots merge`).

use crate::{ExperimentConfig, Setting};

/// Slice `index` of `count`: of the run's (setting, trial) pairs in their
/// order, the k-th belongs to slice k mod count, so that slices differ in
/// size by at most one pair and each holds settings and trials alike.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slice {
    pub index: usize,
    pub count: usize,
}

impl Slice {
    /// The (setting, trial) pairs of `cfg` this slice runs, in the run's order.
    pub fn trials(&self, cfg: &ExperimentConfig) -> Vec<(Setting, usize)> {
        cfg.trial_order()
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % self.count == self.index)
            .map(|(_, p)| p)
            .collect()
    }
}

impl std::fmt::Display for Slice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Slice {
    type Err = String;

    /// `I/N`: slice I (from 0) of N.
    fn from_str(s: &str) -> Result<Slice, String> {
        let bad = || format!("'{s}' is not I/N with 0 <= I < N (slice I of N, counted from 0)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) =
            (i.trim().parse::<usize>().map_err(|_| bad())?, n.trim().parse::<usize>().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Slice { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slices_of_a_run_hold_each_of_its_trials_once() {
        let cfg = ExperimentConfig::resolve("exp1a", &crate::Overrides::default()).unwrap();
        let all = cfg.trial_order();
        for count in [1, 2, 3, 7, 60, 61] {
            let mut seen: Vec<_> = (0..count).flat_map(|index| Slice { index, count }.trials(&cfg)).collect();
            seen.sort_by_key(|&(s, t)| all.iter().position(|&p| p == (s, t)));
            assert_eq!(seen, all, "{count} slices");
        }
        assert_eq!(Slice { index: 1, count: 4 }.trials(&cfg).len(), 15, "60 trials in 4 slices");
    }

    #[test]
    fn a_slice_is_i_of_n_from_0() {
        assert_eq!("2/5".parse::<Slice>(), Ok(Slice { index: 2, count: 5 }));
        assert_eq!("2/5".parse::<Slice>().unwrap().to_string(), "2/5");
        for bad in ["5/5", "1/0", "1", "a/3", "-1/3", ""] {
            assert!(bad.parse::<Slice>().unwrap_err().contains("I/N"), "{bad}");
        }
    }
}
