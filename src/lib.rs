//! `kilobots`: evolve look-up-table controllers for a simulated Kilobot swarm.
//!
//! This crate is the embedded default: the GA (`ga_node`), the controllers
//! (`kilobot_controller_node`) and the simulation core (`kilobot_sim_node`)
//! wired together in one process, plus the presets, the outputs and the CLI.

pub mod bag;
pub mod cli;
pub mod compare;
pub mod evolve;
pub mod experiment;
pub mod lutfile;
pub mod output;
pub mod plot;
pub mod record;
pub mod replay;
pub mod report;
pub mod ros;
pub mod setting;
pub mod snapshot;

pub use evolve::{Evaluator, GenerationRecord, TrialResult, run_experiment, run_trial};
pub use experiment::{ExperimentConfig, Overrides};
pub use setting::Setting;
