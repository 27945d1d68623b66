//! Experiment configuration: a preset or a user's YAML file, with CLI
//! overrides, validated into a typed [`ExperimentConfig`].

use crate::overrides::Overrides;
use crate::setting::Setting;
use kilobot_controller::{Alone, DistanceAggregate, GENOME_LEN, IndexBins, NegativeLight, SituationIndex, Task};
use kilobot_ga::{GaParams, OptimizerKind};
use kilobot_sim::{ConfigError, FitnessConfig, MetricsConfig, SimConfig};
use serde::{Deserialize, Serialize};

/// The four experiments of the paper, each a preset of the same name.
pub const PAPER_EXPERIMENTS: [&str; 4] = ["exp1a", "exp1b", "exp2a", "exp2b"];

/// The shipped presets: (name, YAML text). The paper's four first.
pub const PRESETS: [(&str, &str); 11] = [
    ("exp1a", include_str!("../../../presets/exp1a.yaml")),
    ("exp1b", include_str!("../../../presets/exp1b.yaml")),
    ("exp2a", include_str!("../../../presets/exp2a.yaml")),
    ("exp2b", include_str!("../../../presets/exp2b.yaml")),
    ("exp1a-clonal", include_str!("../../../presets/exp1a-clonal.yaml")),
    ("exp1b-k5", include_str!("../../../presets/exp1b-k5.yaml")),
    ("exp1a-evolved", include_str!("../../../presets/exp1a-evolved.yaml")),
    ("exp1b-evolved", include_str!("../../../presets/exp1b-evolved.yaml")),
    ("exp2a-evolved", include_str!("../../../presets/exp2a-evolved.yaml")),
    ("exp2b-evolved", include_str!("../../../presets/exp2b-evolved.yaml")),
    ("exp1a-kilobot", include_str!("../../../presets/exp1a-kilobot.yaml")),
];

/// Whether the D letter of a setting decides the distance aggregate, or the
/// config forces one (MODEL.md §9: the paper says Exp 2a/2b used the mean).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum DistanceChoice {
    /// Mean with D, sum without.
    Auto,
    Sum,
    Mean,
}

/// How a generation is evaluated (MODEL.md §10). Config files and the command
/// line name it the same way (`heterogeneous`, `clonal`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum EvaluationMode {
    /// The paper: robot i runs individual i, all in one swarm.
    #[default]
    Heterogeneous,
    /// Individual i is scored in a swarm where every robot runs it.
    Clonal,
}

impl std::fmt::Display for EvaluationMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use clap::ValueEnum;
        f.write_str(self.to_possible_value().expect("no variant is skipped").get_name())
    }
}

fn one() -> usize {
    1
}

/// The GA's operators (MODEL.md §7); the population is the robot count.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaConfig {
    /// Best individuals copied unchanged (1).
    pub elites: usize,
    /// Individuals per tournament (2: binary tournament).
    pub tournament_size: usize,
    /// Probability that a child is a single-point crossover (0.3).
    pub crossover_rate: f64,
    /// Per-gene mutation probability in settings with M (0.02).
    pub mutation_rate: f64,
}

/// One experiment: everything needed to re-run it exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Short name, used for the default output folder.
    pub name: String,
    /// One line on what the experiment is.
    #[serde(default)]
    pub description: String,
    /// positive (posP) or negative (negP) phototaxis.
    pub task: Task,
    /// Settings to run by default, by name (O, OM, ODM, N, NM, NDM, B...).
    pub settings: Vec<Setting>,
    /// Independent evolutionary runs per setting.
    pub trials: usize,
    /// Generations per run.
    pub generations: usize,
    /// Master seed; trial t of every setting uses the same trial seed.
    pub seed: u64,
    pub distance_aggregate: DistanceChoice,
    /// A lone robot's distance term: `worst` (MODEL.md §5, the aggregate's
    /// largest value) or `range` (the range, 100 mm, under both aggregates).
    #[serde(default)]
    pub alone: Alone,
    /// negP's light term: `inverse` (the paper's 1 / max(light_term, 0.01),
    /// MODEL.md §5) or `linear` (the reading itself, beyond the paper; see
    /// [`NegativeLight`]). posP ignores it.
    #[serde(default)]
    pub negative_light: NegativeLight,
    /// Which values getIndex's ten bins cover: `full`, `[0, p_max]` (MODEL.md
    /// §5), or `reachable`, from the closest two robot centres can be (beyond
    /// the paper). Unwritten when `full`, so that the configs of the paper's
    /// binning keep their YAML and config hash.
    #[serde(default, skip_serializing_if = "IndexBins::is_full")]
    pub index_bins: IndexBins,
    /// heterogeneous (paper) or clonal (MODEL.md §10).
    #[serde(default)]
    pub evaluation: EvaluationMode,
    /// ga (the paper's, MODEL.md §7), cmaes or es; the `ga` section's operators
    /// and a setting's M letter apply to the GA only.
    #[serde(default)]
    pub optimizer: OptimizerKind,
    /// Independent placements per generation, fitness averaged (1).
    #[serde(default = "one")]
    pub evaluations_per_generation: usize,
    /// Ticks at which the arena snapshots of a final-generation evaluation
    /// are drawn (paper figures 5, 8, 11, 14); ticks past the end are
    /// dropped, and the last tick is always drawn.
    #[serde(default)]
    pub snapshot_ticks: Vec<u64>,
    pub sim: SimConfig,
    pub metrics: MetricsConfig,
    pub fitness: FitnessConfig,
    pub ga: GaConfig,
}

/// FNV-1a of `text`, as 16 hex digits.
fn fnv1a_hex(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// A config section as YAML (every section serialises).
fn yaml<T: Serialize>(section: &T) -> String {
    serde_yaml::to_string(section).expect("config sections always serialise")
}

/// The most trials one run may ask for.
pub const MAX_TRIALS: usize = 10_000;
/// The most generations one trial may ask for.
pub const MAX_GENERATIONS: usize = 100_000;
/// What a run may plan to hold in memory (populations of every generation):
/// a sixth of the 24 GiB machines this project runs on.
pub const MEMORY_BUDGET_BYTES: u64 = 4 << 30;
const GIB: f64 = (1u64 << 30) as f64;

/// Why a config could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("unknown preset '{0}' and no such file; the presets are {presets}", presets = preset_names().join(", "))]
    UnknownPreset(String),
    #[error("cannot read {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("{origin}: malformed config: {source}")]
    Yaml { origin: String, source: serde_yaml::Error },
    #[error("{0}")]
    Invalid(#[from] ConfigError),
}

pub fn preset_names() -> Vec<&'static str> {
    PRESETS.iter().map(|(n, _)| *n).collect()
}

fn check(ok: bool, field: &str, message: impl FnOnce() -> String) -> Result<(), ConfigError> {
    if ok { Ok(()) } else { Err(ConfigError::new(field, message())) }
}

impl ExperimentConfig {
    /// Loads a preset by name, or else a YAML file at that path.
    pub fn load(preset_or_path: &str) -> Result<ExperimentConfig, LoadError> {
        let cfg = ExperimentConfig::parse(preset_or_path)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// A preset or file, parsed but not yet validated.
    fn parse(preset_or_path: &str) -> Result<ExperimentConfig, LoadError> {
        if let Some((_, text)) = PRESETS.iter().find(|(n, _)| *n == preset_or_path) {
            return ExperimentConfig::parse_yaml(text, &format!("preset {preset_or_path}"));
        }
        let path = std::path::Path::new(preset_or_path);
        if !path.exists() {
            return Err(LoadError::UnknownPreset(preset_or_path.to_string()));
        }
        let text = std::fs::read_to_string(path)
            .map_err(|source| LoadError::Read { path: preset_or_path.to_string(), source })?;
        ExperimentConfig::parse_yaml(&text, preset_or_path)
    }

    /// Parses and validates YAML text; `origin` names it in errors.
    pub fn from_yaml(text: &str, origin: &str) -> Result<ExperimentConfig, LoadError> {
        let cfg = ExperimentConfig::parse_yaml(text, origin)?;
        cfg.validate()?;
        Ok(cfg)
    }

    fn parse_yaml(text: &str, origin: &str) -> Result<ExperimentConfig, LoadError> {
        serde_yaml::from_str(text).map_err(|source| LoadError::Yaml { origin: origin.to_string(), source })
    }

    /// The config as YAML, enough to re-run exactly.
    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(self).expect("an ExperimentConfig always serialises")
    }

    /// Loads a preset or file (as [`ExperimentConfig::load`]) and applies
    /// `overrides`; what is validated is the config with the overrides (a
    /// file too large to run whole may be run a generation at a time).
    pub fn resolve(preset_or_path: &str, overrides: &Overrides) -> Result<ExperimentConfig, LoadError> {
        Ok(ExperimentConfig::parse(preset_or_path)?.with_overrides(overrides)?)
    }

    /// Applies command-line overrides, then validates again.
    pub fn with_overrides(mut self, o: &Overrides) -> Result<ExperimentConfig, ConfigError> {
        if !o.settings.is_empty() {
            self.settings = o.settings.clone();
        }
        if let Some(v) = o.trials {
            self.trials = v;
        }
        if let Some(v) = o.generations {
            self.generations = v;
        }
        if let Some(v) = o.sim.ticks {
            self.sim.ticks = v;
        }
        if let Some(v) = o.sim.robots {
            self.sim.robots.count = v;
        }
        if let Some(v) = o.seed {
            self.seed = v;
        }
        if let Some(v) = o.sim.physics {
            self.sim.physics.backend = v;
        }
        if let Some(v) = o.sim.motion {
            self.sim.robots.motion = v;
        }
        if let Some(v) = o.sim.light_height_m {
            self.sim.light.height_m = v;
        }
        if let Some(v) = o.sim.light_intensity {
            self.sim.light.intensity = v;
        }
        if let Some(v) = o.sim.light_noise_probability {
            self.sim.noise.light_probability = v;
        }
        if let Some(v) = o.sim.distance_sigma_mm {
            self.sim.noise.distance_sigma_mm = v;
        }
        if let Some(v) = o.distance_aggregate {
            self.distance_aggregate = v;
        }
        if let Some(v) = o.optimizer {
            self.optimizer = v;
        }
        if let Some(v) = o.alone {
            self.alone = v;
        }
        if let Some(v) = o.negative_light {
            self.negative_light = v;
        }
        if let Some(v) = o.index_bins {
            self.index_bins = v;
        }
        if let Some(v) = o.evaluation {
            self.evaluation = v;
        }
        if let Some(v) = o.evaluations_per_generation {
            self.evaluations_per_generation = v;
        }
        if let Some(v) = o.tournament_size {
            self.ga.tournament_size = v;
        }
        if let Some(v) = o.elites {
            self.ga.elites = v;
        }
        if let Some(v) = o.crossover_rate {
            self.ga.crossover_rate = v;
        }
        if let Some(v) = o.mutation_rate {
            self.ga.mutation_rate = v;
        }
        if let Some(v) = o.alpha {
            self.fitness.alpha = v;
        }
        if let Some(v) = o.max_k {
            self.fitness.max_k = v;
        }
        if let Some(v) = o.scored_share {
            self.fitness.scored_share = v;
        }
        self.validate()?;
        Ok(self)
    }

    /// Checks every field; the error names the first bad one and what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(!self.settings.is_empty(), "settings", || "needs at least one setting, e.g. [N]".into())?;
        check((1..=MAX_TRIALS).contains(&self.trials), "trials", || {
            format!("must be between 1 and {MAX_TRIALS}, got {}", self.trials)
        })?;
        check((1..=MAX_GENERATIONS).contains(&self.generations), "generations", || {
            format!("must be between 1 and {MAX_GENERATIONS}, got {}", self.generations)
        })?;
        check((1..=1000).contains(&self.evaluations_per_generation), "evaluations_per_generation", || {
            format!("must be between 1 and 1000, got {}", self.evaluations_per_generation)
        })?;
        self.sim.validate().map_err(|e| e.within("sim"))?;
        check(self.sim.robots.count >= 2, "sim.robots.count", || {
            "must be at least 2: the GA population is one individual per robot".into()
        })?;
        check(self.index(&self.settings[0]).lowest_value < self.sim.comm.range_mm, "index_bins", || {
            format!(
                "reachable bins start at two robot radii ({} mm), which must be below the communication range ({} mm)",
                self.contact_mm(),
                self.sim.comm.range_mm
            )
        })?;
        self.metrics.validate().map_err(|e| e.within("metrics"))?;
        self.fitness.validate().map_err(|e| e.within("fitness"))?;
        let planned = self.planned_memory_bytes();
        check(planned <= MEMORY_BUDGET_BYTES, "generations", || {
            format!(
                "settings x trials x generations x robots is too large: the run would hold {:.1} GiB of populations, more than the {:.0} GiB budget; run fewer trials or generations per invocation",
                planned as f64 / GIB,
                MEMORY_BUDGET_BYTES as f64 / GIB
            )
        })?;
        // Validated with mutation on, so that a rate no setting uses is still a probability.
        self.ga_params(true)
            .validate()
            .map_err(|e| ConfigError::new(e.field().unwrap_or_else(|| "ga".into()), e.requirement()))
    }

    /// What a run keeps in memory until it writes its results: every
    /// generation's population and fitness, per setting and trial.
    pub fn planned_memory_bytes(&self) -> u64 {
        let per_generation = self.sim.robots.count as u64 * (GENOME_LEN as u64 + 1) * 8 + 256;
        (self.settings.len() as u64)
            .saturating_mul(self.trials as u64)
            .saturating_mul(self.generations as u64)
            .saturating_mul(per_generation)
    }

    /// The snapshot ticks that fall inside an evaluation, with the last tick, sorted.
    pub fn snapshots(&self) -> Vec<u64> {
        let mut t: Vec<u64> = self.snapshot_ticks.iter().copied().filter(|&t| t < self.sim.ticks).collect();
        t.push(self.sim.ticks);
        t.sort_unstable();
        t.dedup();
        t
    }

    /// Every (setting, trial) of the run, in the order the trials start and
    /// their results are listed.
    pub fn trial_order(&self) -> Vec<(Setting, usize)> {
        self.settings.iter().flat_map(|&s| (0..self.trials).map(move |t| (s, t))).collect()
    }

    /// Evaluations one generation runs: K placements, each run by every
    /// individual's clone swarm in clonal mode.
    pub fn runs_per_generation(&self) -> usize {
        let swarms = match self.evaluation {
            EvaluationMode::Heterogeneous => 1,
            EvaluationMode::Clonal => self.sim.robots.count,
        };
        self.evaluations_per_generation * swarms
    }

    /// Simulated robot-ticks one generation costs.
    pub fn robot_ticks_per_generation(&self) -> f64 {
        self.runs_per_generation() as f64 * self.sim.ticks as f64 * self.sim.robots.count as f64
    }

    /// The situation index of `setting` under this experiment's task.
    pub fn index(&self, setting: &Setting) -> SituationIndex {
        let distance = match self.distance_aggregate {
            DistanceChoice::Auto => setting.distance(),
            DistanceChoice::Sum => DistanceAggregate::Sum,
            DistanceChoice::Mean => DistanceAggregate::Mean,
        };
        SituationIndex {
            task: self.task,
            light: setting.light,
            distance,
            range_mm: self.sim.comm.range_mm,
            alone: self.alone,
            negative_light: self.negative_light,
            lowest_value: match self.index_bins {
                IndexBins::Full => 0.0,
                IndexBins::Reachable => self.contact_mm(),
            },
        }
    }

    /// The closest two robot centres can be, in mm: two radii.
    fn contact_mm(&self) -> f64 {
        2.0 * self.sim.robots.radius_m * 1000.0
    }

    /// A simulation of this experiment whose fitness scores `setting`.
    pub fn simulation(&self, setting: &Setting) -> Result<kilobot_sim::Simulation, ConfigError> {
        kilobot_sim::Simulation::new(self.sim.clone(), self.metrics.clone(), self.index(setting), self.fitness.clone())
    }

    /// A short digest of the resolved config's YAML, written next to results.
    pub fn config_hash(&self) -> String {
        fnv1a_hex(&self.to_yaml())
    }

    /// A digest of everything an evaluation of `setting` depends on (the
    /// simulation, metrics and fitness config and the situation index), so
    /// that a simulator and a GA started with different flags say so
    /// instead of silently disagreeing.
    pub fn fingerprint(&self, setting: &Setting) -> String {
        fnv1a_hex(&format!(
            "{}{}{}{}",
            yaml(&self.sim),
            yaml(&self.metrics),
            yaml(&self.fitness),
            yaml(&self.index(setting))
        ))
    }

    /// The GA's parameters; mutation only where the setting has M.
    pub fn ga_params(&self, mutation: bool) -> GaParams {
        GaParams {
            population: self.sim.robots.count,
            genome_len: GENOME_LEN,
            elites: self.ga.elites,
            tournament_size: self.ga.tournament_size,
            crossover_rate: self.ga.crossover_rate,
            mutation_rate: if mutation { self.ga.mutation_rate } else { 0.0 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_loads_and_validates() {
        for (name, _) in PRESETS {
            let cfg = ExperimentConfig::load(name).unwrap();
            assert_eq!(cfg.name, name);
            let again = ExperimentConfig::from_yaml(&cfg.to_yaml(), "round trip").unwrap();
            assert_eq!(again, cfg, "{name} survives a YAML round trip");
        }
    }

    /// The motion model (MODEL.md §10) is a key a config may leave out: the
    /// paper's drive then, written as before (so the configs and
    /// fingerprints of runs made before it existed stay what they were);
    /// `exp1a-kilobot` and `--motion kilobot` ask for Kilobot motion, and a
    /// graph node started without it is told apart by the fingerprint.
    #[test]
    fn the_motion_model_defaults_to_the_differential_drive_and_is_written_only_when_kilobot() {
        let paper = ExperimentConfig::load("exp1a").unwrap();
        assert_eq!(paper.sim.robots.motion, kilobot_sim::Motion::Differential);
        assert!(!paper.to_yaml().contains("motion") && !paper.to_yaml().contains("kilobot_"));
        let preset = ExperimentConfig::load("exp1a-kilobot").unwrap();
        assert_eq!(preset.sim.robots.motion, kilobot_sim::Motion::Kilobot);
        let mut overrides = Overrides::default();
        overrides.sim.motion = Some(kilobot_sim::Motion::Kilobot);
        let flagged = ExperimentConfig::resolve("exp1a", &overrides).unwrap();
        assert!(flagged.to_yaml().contains("motion: kilobot"));
        let n: Setting = "N".parse().unwrap();
        assert_ne!(flagged.fingerprint(&n), paper.fingerprint(&n));
        let mut slow = preset.clone();
        slow.sim.robots.kilobot_turn_deg_s = 0.0;
        assert!(slow.validate().unwrap_err().to_string().contains("robots.kilobot_turn_deg_s"));
    }
}
