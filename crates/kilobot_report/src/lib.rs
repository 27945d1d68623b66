//! What a run leaves on disk and shows on the terminal: `config.yaml`,
//! `generations.csv`, `populations/` (written and read back), the figures
//! (plotters, PNG and SVG), `report.md`, arena snapshots re-run from their
//! seed, runs compared side by side (with their statistics), the sensitivity
//! tables of a study read from its generations alone, frames drawn
//! from a bag, and the progress bars of a run; and the run folder itself:
//! its lock and its checkpoints.

pub mod checkpoint;
pub mod compare;
pub mod output;
pub mod plot;
pub mod progress;
pub mod replay;
pub mod report;
pub mod sensitivity;
pub mod snapshot;
pub mod stats;
