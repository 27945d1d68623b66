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
pub mod generation;
pub mod lutfile;
pub mod overrides;
pub mod results;
pub mod setting;
pub mod slice;

pub use evolve::{
    Cancel, EvolveError, FinishedGeneration, Hooks, Journal, NoJournal, Progress, Quiet, Tee, run_experiment,
    run_trial, run_trials, trial_seed,
};
pub use experiment::{EvaluationMode, ExperimentConfig, LoadError};
pub use generation::{EvaluationBackend, Evaluator};
pub use overrides::{Overrides, RunOptions, SimOverrides};
pub use results::{CsvError, GenerationRecord, Individual, TrialResult, generations_csv};
pub use setting::Setting;
pub use slice::Slice;
