//! Parameter settings of the paper's Table 2 (O, OM, ODM, N, NM, NDM) and
//! the blind control B of SPEC 5, parsed from their names.

use kilobot_controller_node::{DistanceAggregate, LightTerm};
use std::fmt;
use std::str::FromStr;

/// One parameter setting: how the light enters the situation value, whether
/// distances are averaged, whether offspring mutate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Setting {
    /// O, N or B.
    pub light: LightTerm,
    /// D: average the perceived distances instead of summing them.
    pub mean_distance: bool,
    /// M: mutate offspring.
    pub mutation: bool,
}

/// The six settings of the paper, in its order.
pub const PAPER_SETTINGS: [&str; 6] = ["O", "OM", "ODM", "N", "NM", "NDM"];

impl Setting {
    /// The distance aggregate of this setting (D: mean, otherwise sum).
    pub fn distance(&self) -> DistanceAggregate {
        if self.mean_distance { DistanceAggregate::Mean } else { DistanceAggregate::Sum }
    }
}

impl FromStr for Setting {
    type Err = String;

    /// Parses `O`, `N` or `B` followed by an optional `D` and an optional `M`, in that order.
    fn from_str(s: &str) -> Result<Setting, String> {
        let bad = || {
            format!(
                "unknown setting '{s}': a setting is O, N or B, then optionally D (mean distance), then optionally M (mutation), e.g. {}",
                PAPER_SETTINGS.join(", ")
            )
        };
        let mut chars = s.chars();
        let light = match chars.next() {
            Some('O') => LightTerm::Original,
            Some('N') => LightTerm::Normalised,
            Some('B') => LightTerm::Blind,
            _ => return Err(bad()),
        };
        let rest: String = chars.collect();
        let (mean_distance, mutation) = match rest.as_str() {
            "" => (false, false),
            "D" => (true, false),
            "M" => (false, true),
            "DM" => (true, true),
            _ => return Err(bad()),
        };
        Ok(Setting { light, mean_distance, mutation })
    }
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let base = match self.light {
            LightTerm::Original => "O",
            LightTerm::Normalised => "N",
            LightTerm::Blind => "B",
        };
        write!(f, "{base}{}{}", if self.mean_distance { "D" } else { "" }, if self.mutation { "M" } else { "" })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_paper_setting_round_trips() {
        for name in PAPER_SETTINGS.iter().chain(&["B", "BD", "BDM", "ND", "OD"]) {
            assert_eq!(name.parse::<Setting>().unwrap().to_string(), *name);
        }
        let ndm: Setting = "NDM".parse().unwrap();
        assert_eq!(ndm, Setting { light: LightTerm::Normalised, mean_distance: true, mutation: true });
    }

    #[test]
    fn bad_names_are_refused_with_the_allowed_form() {
        for bad in ["", "X", "NMD", "NN", "n", "ODMX"] {
            let e = bad.parse::<Setting>().unwrap_err();
            assert!(e.contains("a setting is O, N or B"), "{e}");
        }
    }
}
