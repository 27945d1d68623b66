//! Parameter settings of the paper's Table 2 (O, OM, ODM, N, NM, NDM) and
//! the blind control B of MODEL.md §5: a typed value, read and written (in
//! configs, CSV, JSON and on the command line) as its letters.

use kilobot_controller::{DistanceAggregate, LightTerm};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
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

const fn setting(light: LightTerm, mean_distance: bool, mutation: bool) -> Setting {
    Setting { light, mean_distance, mutation }
}

/// The six settings of the paper, in its order: O, OM, ODM, N, NM, NDM.
pub const PAPER_SETTINGS: [Setting; 6] = [
    setting(LightTerm::Original, false, false),
    setting(LightTerm::Original, false, true),
    setting(LightTerm::Original, true, true),
    setting(LightTerm::Normalised, false, false),
    setting(LightTerm::Normalised, false, true),
    setting(LightTerm::Normalised, true, true),
];

/// A setting name that is not O, N or B followed by an optional D and M.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown setting '{0}': a setting is O, N or B, then optionally D (mean distance), then optionally M (mutation), e.g. {paper}",
    paper = paper_names()
)]
pub struct SettingError(pub String);

fn paper_names() -> String {
    PAPER_SETTINGS.iter().map(Setting::to_string).collect::<Vec<_>>().join(", ")
}

impl Setting {
    /// The distance aggregate of this setting (D: mean, otherwise sum).
    pub fn distance(&self) -> DistanceAggregate {
        if self.mean_distance { DistanceAggregate::Mean } else { DistanceAggregate::Sum }
    }
}

impl FromStr for Setting {
    type Err = SettingError;

    /// Parses `O`, `N` or `B` followed by an optional `D` and an optional `M`, in that order.
    fn from_str(s: &str) -> Result<Setting, SettingError> {
        let bad = || SettingError(s.to_string());
        let mut chars = s.chars();
        let light = match chars.next() {
            Some('O') => LightTerm::Original,
            Some('N') => LightTerm::Normalised,
            Some('B') => LightTerm::Blind,
            _ => return Err(bad()),
        };
        let (mean_distance, mutation) = match chars.as_str() {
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

impl Serialize for Setting {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Setting {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Setting, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setting_round_trips_through_its_name() {
        let names = ["O", "OM", "ODM", "N", "NM", "NDM", "B", "BD", "BDM", "ND", "OD"];
        for name in names {
            assert_eq!(name.parse::<Setting>().unwrap().to_string(), name);
        }
        assert_eq!(paper_names(), "O, OM, ODM, N, NM, NDM");
        let ndm: Setting = "NDM".parse().unwrap();
        assert_eq!(ndm, Setting { light: LightTerm::Normalised, mean_distance: true, mutation: true });
        let json = serde_json::to_string(&vec![ndm, PAPER_SETTINGS[0]]).unwrap();
        assert_eq!(json, r#"["NDM","O"]"#);
        assert_eq!(serde_json::from_str::<Vec<Setting>>(&json).unwrap(), vec![ndm, PAPER_SETTINGS[0]]);
    }

    #[test]
    fn bad_names_are_refused_with_the_allowed_form() {
        for bad in ["", "X", "NMD", "NN", "n", "ODMX"] {
            let e = bad.parse::<Setting>().unwrap_err().to_string();
            assert!(e.contains("a setting is O, N or B"), "{e}");
        }
        let e = serde_json::from_str::<Setting>(r#""NX""#).unwrap_err().to_string();
        assert!(e.contains("unknown setting 'NX'"), "{e}");
    }
}
