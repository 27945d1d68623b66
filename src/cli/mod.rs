//! The `kilobots` command line: the clap definition of every command, and
//! the dispatch. Each command lives in its own module and returns
//! `Result<ExitCode, Failure>`; [`kilobot_evolve::exit`] turns a failure
//! into its exit code, here and nowhere else.

mod bag;
mod evaluate;
mod evolve;
mod export;
mod merge;
mod results;
mod security;
mod sweep;

use clap::{Parser, Subcommand};
pub use kilobot_evolve::RunOptions as RunArgs;
use kilobot_evolve::exit::{BadArgument, Failure, exit_code};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Evolve look-up-table controllers for a simulated Kilobot swarm.
#[derive(Parser, Debug)]
#[command(name = "kilobots", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run the GA on a preset or config file and write config.yaml,
    /// generations.csv, populations/, figures/, report.md and bag/ into the output folder.
    Evolve(evolve::EvolveArgs),
    /// Run all six settings of one or all experiments of the paper, then
    /// draw the figures and write report.md (per experiment, and a summary for all).
    Reproduce(results::ReproduceArgs),
    /// Redraw every figure and report.md of existing results (a folder of
    /// `evolve` or `reproduce`).
    Plot {
        /// The results folder.
        dir: PathBuf,
    },
    /// Run one evaluation (or a few) of a given LUT or population and print
    /// the fitness and behavioural metrics.
    Evaluate(evaluate::EvaluateArgs),
    /// Join the folders of a run's slices (`evolve --trial-slice I/N`) into
    /// the folder the whole run writes: generations.csv, populations/,
    /// figures/, report.md and bag/, byte for byte.
    Merge(merge::MergeArgs),
    /// A run as N slices for a batch scheduler: writes OUT/sweep/ with a
    /// Slurm job array and its merge (`--emit slurm`) or a GNU parallel
    /// script (`--emit parallel`). README, "On a cluster".
    Sweep(sweep::SweepArgs),
    /// Compare evolution runs side by side: LABEL=RUN_DIR arguments; writes
    /// OUT/comparison.{png,svg} and OUT/compare.md.
    Compare {
        /// Output folder.
        #[arg(long, short = 'o')]
        out: PathBuf,
        /// Runs to compare, each LABEL=RUN_DIR (a folder written by `evolve`).
        #[arg(required = true)]
        runs: Vec<String>,
    },
    /// Test, from each run's generations.csv, every setting against its
    /// blind control and every run against the first (a study that changes
    /// one choice of the model per run); writes the tables to OUT.
    Sensitivity {
        /// The Markdown file to write.
        #[arg(long, short = 'o')]
        out: PathBuf,
        /// Runs, each LABEL=RUN_DIR (a folder with config.yaml and
        /// generations.csv or generations.csv.zst); the first is the model
        /// as specified.
        #[arg(required = true)]
        runs: Vec<String>,
    },
    /// Print a bag's topics, types, message counts, duration and config.
    Inspect(bag::InspectArgs),
    /// Replay a recorded bag: `--publish` plays it on ROS 2 with /clock,
    /// `--render OUT.gif` draws the arena, robots, headings and lights.
    Replay(bag::ReplayArgs),
    /// List the presets and the parameter settings.
    Presets,
    /// Write an evolved controller for a real robot: `export kilolib`
    /// writes a kilolib program for Kilobots.
    #[command(subcommand)]
    Export(export::ExportCommand),
    /// Secure the graph (DDS Security as SROS2 sets it up): make a keystore
    /// and its enclaves; run with `--secure KEYSTORE` or ROS_SECURITY_* set.
    #[command(subcommand)]
    Security(security::SecurityCommand),
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    exit_code(match cli.command {
        Command::Presets => results::presets(),
        Command::Evolve(args) => evolve::evolve(args),
        Command::Reproduce(args) => results::reproduce(args),
        Command::Plot { dir } => results::plot(&dir),
        Command::Evaluate(args) => evaluate::evaluate(args),
        Command::Inspect(args) => bag::inspect(args),
        Command::Replay(args) => bag::replay(args),
        Command::Compare { out, runs } => results::compare(&out, &runs),
        Command::Sensitivity { out, runs } => results::sensitivity(&out, &runs),
        Command::Security(cmd) => security::security(cmd),
        Command::Export(cmd) => export::export(cmd),
        Command::Merge(args) => merge::merge(args),
        Command::Sweep(args) => sweep::sweep(args),
    })
}

/// Refuses an `--out` that exists and is not a folder.
pub fn check_out(out: &Path) -> Result<(), Failure> {
    if out.exists() && !out.is_dir() {
        return Err(Failure::usage(BadArgument::new("--out", format!("{} exists and is not a folder", out.display()))));
    }
    Ok(())
}
