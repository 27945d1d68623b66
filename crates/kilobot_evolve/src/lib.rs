//! The embedded evolution, as ARGoS's embedding example: an experiment
//! config (a preset or a YAML file, with command-line overrides, validated),
//! the parameter settings of the paper, the in-process [`Evaluator`] (one
//! simulation, one LUT controller per robot), a generation's evaluations and
//! whole trials run in parallel, and the rows of `generations.csv`.
//!
//! The GA (`kilobot_ga`) asks, the simulation core (`kilobot_sim`) evaluates;
//! this crate wires them together and knows nothing of DDS, bags or figures.
//! The ROS 2 graph runs the same trials through [`EvaluationBackend`].

pub mod evolve;
pub mod exit;
pub mod experiment;
pub mod lutfile;
pub mod setting;

pub use evolve::{
    Cancel, EvaluationBackend, Evaluator, EvolveError, GenerationRecord, Individual, Progress, Quiet, TrialResult,
    generations_csv, run_experiment, run_trial,
};
pub use experiment::{EvaluationMode, ExperimentConfig, LoadError, Overrides, RunOptions};
pub use setting::Setting;
