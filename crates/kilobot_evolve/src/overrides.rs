//! The command-line flags that replace a config's values, declared once
//! (clap `Args`) for every binary that runs an experiment.

use crate::experiment::EvaluationMode;
use crate::setting::Setting;
use kilobot_sim::PhysicsBackend;

/// The flags that change the simulated world of an evaluation, shared by
/// the commands that evolve and by `evaluate`.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct SimOverrides {
    /// Ticks per evaluation.
    #[arg(long)]
    pub ticks: Option<u64>,
    /// Number of robots (= GA population).
    #[arg(long)]
    pub robots: Option<usize>,
    /// Physics backend: kinematic or rapier2d.
    #[arg(long)]
    pub physics: Option<PhysicsBackend>,
    /// How a motor command moves a robot: differential (the paper's wheels
    /// at any speed) or kilobot (each motor on or off, MODEL.md §10).
    #[arg(long)]
    pub motion: Option<kilobot_sim::Motion>,
    /// Height of every light above the floor, in m (`sim.light.height_m`).
    #[arg(long)]
    pub light_height_m: Option<f64>,
    /// The light model's intensity I (`sim.light.intensity`).
    #[arg(long)]
    pub light_intensity: Option<f64>,
    /// Probability that a light reading gets uniform noise (`sim.noise.light_probability`).
    #[arg(long)]
    pub light_noise_probability: Option<f64>,
    /// Standard deviation of the Gaussian noise on each heard distance, in mm
    /// (`sim.noise.distance_sigma_mm`).
    #[arg(long)]
    pub distance_sigma_mm: Option<f64>,
}

/// Values given on the command line that replace the file's: the flags
/// every command that runs an experiment shares, declared once here.
/// The settings are each command's own flag (`--setting`), so not among them.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct Overrides {
    #[arg(skip)]
    pub settings: Vec<Setting>,
    /// Trials per setting.
    #[arg(long)]
    pub trials: Option<usize>,
    /// Generations per trial.
    #[arg(long)]
    pub generations: Option<usize>,
    #[command(flatten)]
    pub sim: SimOverrides,
    /// Master seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// The distance term: auto (the setting's D letter decides), sum or mean
    /// in every setting (the paper's rule for Exp 2a and 2b).
    #[arg(long)]
    pub distance_aggregate: Option<crate::experiment::DistanceChoice>,
    /// How a generation is evaluated: heterogeneous (the paper) or clonal
    /// (every robot runs the individual scored).
    #[arg(long)]
    pub evaluation: Option<EvaluationMode>,
    /// The optimiser: ga (the paper's), cmaes (CMA-ES) or es ((mu/mu, lambda)-ES).
    #[arg(long)]
    pub optimizer: Option<kilobot_ga::OptimizerKind>,
    /// Placements per generation, fitness averaged.
    #[arg(long)]
    pub evaluations_per_generation: Option<usize>,
    /// Individuals per tournament.
    #[arg(long)]
    pub tournament_size: Option<usize>,
    /// Individuals copied unchanged into the next generation.
    #[arg(long)]
    pub elites: Option<usize>,
    /// Probability of single-point crossover per child.
    #[arg(long)]
    pub crossover_rate: Option<f64>,
    /// Per-gene mutation probability (settings with M).
    #[arg(long)]
    pub mutation_rate: Option<f64>,
    /// A lone robot's distance term: worst (MODEL.md §5, the aggregate's largest
    /// value) or range (100 mm under both aggregates).
    #[arg(long)]
    pub alone: Option<kilobot_controller::Alone>,
    /// negP's light term: inverse (the paper's 1 / max(light_term, 0.01)) or
    /// linear (the reading itself, beyond the paper).
    #[arg(long)]
    pub negative_light: Option<kilobot_controller::NegativeLight>,
    /// Which values getIndex's ten bins cover: full ([0, p_max], MODEL.md §5)
    /// or reachable (from two robot radii, beyond the paper).
    #[arg(long)]
    pub index_bins: Option<kilobot_controller::IndexBins>,
    /// Exponent of the local performance P(k) = max_k k^-alpha.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// P(1), the local performance of the best row.
    #[arg(long)]
    pub max_k: Option<f64>,
    /// The share of an evaluation's last ticks whose rows are scored (1:
    /// every tick, the paper; beyond the paper below 1).
    #[arg(long)]
    pub scored_share: Option<f64>,
}

/// The overrides and the run options every command that runs an
/// experiment takes (`kilobots evolve`, `reproduce`, and the nodes, which
/// accept the same flags so that a launch passes them to all alike).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct RunOptions {
    #[command(flatten)]
    pub overrides: Overrides,
    /// Parallel trials (default: all cores; the ROS 2 graph runs one evaluation at a time).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// No progress output.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

impl RunOptions {
    /// `--jobs`, or every core.
    pub fn jobs(&self) -> Result<usize, crate::exit::BadArgument> {
        match self.jobs {
            Some(0) => Err(crate::exit::BadArgument::new("--jobs", "must be at least 1")),
            Some(j) => Ok(j),
            None => Ok(std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)),
        }
    }
}
