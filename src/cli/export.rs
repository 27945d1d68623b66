//! `kilobots export kilolib`: an evolved LUT, or a run's population, as a
//! kilolib program for real Kilobots (kilobot_kilolib writes it).

use kilobot_controller::Lut;
use kilobot_evolve::exit::{BadArgument, Failure};
use kilobot_evolve::lutfile::{self, LutSource};
use kilobot_evolve::{ExperimentConfig, Overrides, Setting};
use kilobot_kilolib::{KilomboLight, KilomboWorld, LightModel, Program};
use kilobot_sim::{Motion, Scenario};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand, Debug)]
pub enum ExportCommand {
    /// Write a LUT controller as a kilolib program: OUT/main.c, OUT/Makefile
    /// (avr-gcc and kilolib) and OUT/kilombo_world.h (the experiment's
    /// arena and lights for Kilombo). README, "On real Kilobots".
    Kilolib(KilolibArgs),
}

#[derive(clap::Args, Debug)]
pub struct KilolibArgs {
    /// The preset or YAML config the LUT was evolved under (its setting
    /// gives the situation index, its sim the range, tick and light).
    pub experiment: String,
    /// A LUT file (rows:, genes:, or a list of 20 numbers) or a population
    /// file from `evolve` (populations/*.json): without --best, one program
    /// in which robot kilo_uid runs individual kilo_uid.
    #[arg(long)]
    pub lut: String,
    /// Setting (default: the experiment's first).
    #[arg(long, short = 's')]
    pub setting: Option<Setting>,
    /// With a population file: only its fittest individual, on every robot.
    #[arg(long)]
    pub best: bool,
    /// The far spot of the light calibration: this many metres on the floor
    /// from the point under the light.
    #[arg(long, default_value_t = 0.5)]
    pub far_spot_m: f64,
    /// The folder to write (made if missing).
    #[arg(long, short = 'o')]
    pub out: PathBuf,
    /// Overwrite main.c, Makefile or kilombo_world.h already in OUT.
    #[arg(long)]
    pub force: bool,
}

pub fn export(cmd: ExportCommand) -> Result<ExitCode, Failure> {
    match cmd {
        ExportCommand::Kilolib(args) => kilolib(args),
    }
}

fn kilolib(args: KilolibArgs) -> Result<ExitCode, Failure> {
    let cfg = ExperimentConfig::resolve(&args.experiment, &Overrides::default()).map_err(Failure::usage)?;
    let setting = args.setting.unwrap_or(cfg.settings[0]);
    let genomes = match lutfile::read(&args.lut).map_err(Failure::usage)? {
        LutSource::Single(genes) => vec![genes],
        LutSource::Population(pop) if args.best => {
            vec![pop.into_iter().max_by(|a, b| a.1.total_cmp(&b.1)).map(|p| p.0).unwrap_or_default()]
        }
        LutSource::Population(pop) => pop.into_iter().map(|p| p.0).collect(),
    };
    let luts = genomes
        .iter()
        .map(|g| Lut::from_genes(g))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Failure::usage(BadArgument::new("--lut", e.to_string())))?;
    if !(args.far_spot_m.is_finite() && args.far_spot_m > 0.0) {
        return Err(Failure::usage(BadArgument::new("--far-spot-m", "must be a distance above 0 m")));
    }
    if !args.force {
        let there: Vec<&str> = kilobot_kilolib::FILES.iter().copied().filter(|f| args.out.join(f).exists()).collect();
        if !there.is_empty() {
            let why = format!("{} already holds {}; pass --force to overwrite", args.out.display(), there.join(", "));
            return Err(Failure::usage(BadArgument::new("--out", why)));
        }
    }
    let sim = &cfg.sim;
    let light = LightModel { height_m: sim.light.height_m, intensity: sim.light.intensity, far_m: args.far_spot_m };
    let lights = match &sim.scenario {
        Scenario::Centre { light } => vec![KilomboLight { from: *light, to: *light, off_tick: None }],
        Scenario::TwoCornersOneOff { lights, off_light, off_tick } => lights
            .iter()
            .enumerate()
            .map(|(i, p)| KilomboLight { from: *p, to: *p, off_tick: (i == *off_light).then_some(*off_tick) })
            .collect(),
        Scenario::Moving { from, to } => vec![KilomboLight { from: *from, to: *to, off_tick: None }],
    };
    let world = KilomboWorld {
        arena_m: sim.arena.size_m,
        radius_m: sim.robots.radius_m,
        lights,
        ticks: sim.ticks,
        noise_probability: sim.noise.light_probability,
        noise_amplitude: sim.noise.light_amplitude,
    };
    let program = Program {
        source: format!("{} --lut {} --setting {setting}", args.experiment, args.lut),
        setting: setting.to_string(),
        index: cfg.index(&setting),
        max_messages: sim.comm.max_messages,
        luts,
        light,
        tick_s: sim.tick_s,
        world,
    };
    let written = program.write(&args.out).map_err(|e| match e {
        kilobot_kilolib::ExportError::Write { .. } => Failure::usage(BadArgument::new("--out", e.to_string())),
        other => Failure::usage(other),
    })?;
    if sim.robots.motion == Motion::Differential {
        eprintln!(
            "note: {} evolved under the differential drive; on a Kilobot each LUT row runs as Kilobot motion does (MODEL.md §10: a motor runs at 0.5 or more), which can behave differently (docs/reality-gap/)",
            args.experiment
        );
    }
    for path in &written {
        println!("wrote {}", path.display());
    }
    let n = program.luts.len();
    println!(
        "{} for setting {setting}; build it with `make -C {} KILOLIB=path/to/kilolib` (README, \"On real Kilobots\")",
        if n == 1 { "one LUT on every robot".to_string() } else { format!("{n} LUTs, one per kilo_uid") },
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
