//! `--record`: what a run puts into its bag.

use std::str::FromStr;

/// `--record`: what goes into the bag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RecordMode {
    /// No bag.
    None,
    /// GA statistics and LUTs of every generation.
    Stats,
    /// As `stats`, plus the full traffic of each trial's final generation (the default).
    Final,
    /// As `stats`, plus the full traffic of every generation.
    All,
    /// As `stats`, plus the full traffic of the listed generations (0-based).
    Gens(Vec<usize>),
}

impl RecordMode {
    /// Whether generation `g` of `generations` has its traffic recorded.
    pub fn traffic_of(&self, g: usize, generations: usize) -> bool {
        match self {
            RecordMode::None | RecordMode::Stats => false,
            RecordMode::Final => g + 1 == generations,
            RecordMode::All => true,
            RecordMode::Gens(list) => list.contains(&g),
        }
    }
}

/// A `--record` value that is none of the modes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct RecordModeError(String);

impl FromStr for RecordMode {
    type Err = RecordModeError;
    fn from_str(s: &str) -> Result<Self, RecordModeError> {
        match s {
            "none" => Ok(RecordMode::None),
            "stats" => Ok(RecordMode::Stats),
            "final" => Ok(RecordMode::Final),
            "all" => Ok(RecordMode::All),
            _ => match s.strip_prefix("gens=") {
                Some(list) => list
                    .split(',')
                    .map(|g| {
                        g.trim()
                            .parse::<usize>()
                            .map_err(|_| RecordModeError(format!("gens=LIST: '{g}' is not a generation number")))
                    })
                    .collect::<Result<Vec<_>, _>>()
                    .map(RecordMode::Gens),
                None => {
                    Err(RecordModeError(format!("unknown record mode '{s}': none, stats, final, all or gens=0,10,149")))
                }
            },
        }
    }
}

/// Prints the mode as the user types it (`final`, `gens=0,10`).
impl std::fmt::Display for RecordMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RecordMode::None => f.write_str("none"),
            RecordMode::Stats => f.write_str("stats"),
            RecordMode::Final => f.write_str("final"),
            RecordMode::All => f.write_str("all"),
            RecordMode::Gens(list) => {
                let list: Vec<String> = list.iter().map(usize::to_string).collect();
                write!(f, "gens={}", list.join(","))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_modes_round_trip_and_bad_ones_say_why() {
        for text in ["none", "stats", "final", "all", "gens=0,10,149"] {
            assert_eq!(text.parse::<RecordMode>().unwrap().to_string(), text);
        }
        assert!("gens=1,x".parse::<RecordMode>().unwrap_err().to_string().contains("'x' is not a generation"));
        assert!("most".parse::<RecordMode>().unwrap_err().to_string().contains("unknown record mode 'most'"));
        assert!(RecordMode::Final.traffic_of(4, 5) && !RecordMode::Final.traffic_of(3, 5));
    }
}
