//! `kilobots evaluate`: one LUT, or a population from a run, evaluated on
//! fresh placements, its fitness and behaviour printed, and optionally the
//! first evaluation rendered as a GIF. Besides the end metrics it prints
//! the phototaxis share averaged over the evaluation (every
//! [`SHARE_EVERY`]th tick and the end) and over its last half, which is
//! what a moving light asks about (exp2b: near the light throughout, not
//! only at the end).

use super::evolve::{serve_live, wait_for_watcher};
use kilobot_evolve::exit::{BadArgument, Failure, StopSignals};
use kilobot_evolve::generation::ShownEvaluation;
use kilobot_evolve::lutfile::{self, LutSource};
use kilobot_evolve::{Evaluator, ExperimentConfig, Overrides, Setting, SimOverrides};
use kilobot_live::FoxgloveArgs;
use kilobot_live::stream::{Pace, Stop, TickTopics, advertise_all, stream_evaluation};
use kilobot_msgs::topics::Topic;
use kilobot_report::snapshot::Frame;
use kilobot_ros::traffic;
use kilobot_sim::EvaluationSeed;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// A preset name or a YAML config file.
    pub experiment: String,
    /// A LUT file (rows:, genes:, or a list of 20 numbers) or a population
    /// file from `evolve` (populations/*.json).
    #[arg(long)]
    pub lut: String,
    /// Setting (default: the experiment's first).
    #[arg(long, short = 's')]
    pub setting: Option<Setting>,
    /// With a population file: put its fittest individual on every robot
    /// instead of individual i on robot i.
    #[arg(long)]
    pub best: bool,
    /// Independent placements to evaluate (seeds 0..K of the trial seed).
    #[arg(long, default_value_t = 1)]
    pub evaluations: u64,
    /// Trial seed of the placements and noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Ticks, robots (a single LUT runs on every robot) and physics.
    #[command(flatten)]
    pub sim: SimOverrides,
    /// Write an animated GIF of the first evaluation.
    #[arg(long)]
    pub render: Option<PathBuf>,
    /// Ticks between two frames of the GIF.
    #[arg(long, default_value_t = 50)]
    pub render_every: u64,
    /// Each evaluation streamed live to Foxglove, one after the other, as
    /// it is printed (with --foxglove-wait: once a client subscribes to
    /// /kilobots/markers).
    #[command(flatten)]
    pub live: FoxgloveArgs,
}

/// Ticks between two samples of the phototaxis share over time.
pub const SHARE_EVERY: u64 = 100;

/// The config, the swarm (one genome per robot) and the setting to evaluate.
fn prepare(args: &EvaluateArgs) -> Result<(ExperimentConfig, Vec<Vec<f64>>, Setting), Failure> {
    let o = Overrides { sim: args.sim.clone(), ..Overrides::default() };
    let mut cfg = ExperimentConfig::resolve(&args.experiment, &o).map_err(Failure::usage)?;
    let n = cfg.sim.robots.count;
    let swarm: Vec<Vec<f64>> = match lutfile::read(&args.lut).map_err(Failure::usage)? {
        LutSource::Single(g) => vec![g; n],
        LutSource::Population(pop) if args.best => {
            let best = pop.iter().max_by(|a, b| a.1.total_cmp(&b.1)).map(|p| p.0.clone()).unwrap_or_default();
            vec![best; n]
        }
        LutSource::Population(pop) => {
            if args.sim.robots.is_none() {
                cfg.sim.robots.count = pop.len();
                cfg.validate().map_err(Failure::usage)?;
            } else if pop.len() != n {
                let why = format!(
                    "the population has {} individuals but --robots is {n}; drop --robots or use --best",
                    pop.len()
                );
                return Err(Failure::usage(BadArgument::new("--lut", why)));
            }
            pop.into_iter().map(|p| p.0).collect()
        }
    };
    let setting = args.setting.unwrap_or(cfg.settings[0]);
    if args.evaluations == 0 {
        return Err(Failure::usage(BadArgument::new("--evaluations", "must be at least 1")));
    }
    if args.render_every == 0 {
        return Err(Failure::usage(BadArgument::new("--render-every", "must be at least 1")));
    }
    if let Some(r) = &args.render
        && r.extension().is_none_or(|e| e != "gif")
    {
        return Err(Failure::usage(BadArgument::new("--render", format!("{} must end in .gif", r.display()))));
    }
    Ok((cfg, swarm, setting))
}

pub fn evaluate(args: EvaluateArgs) -> Result<ExitCode, Failure> {
    let (cfg, swarm, setting) = prepare(&args)?;
    let mut evaluator = Evaluator::new(&cfg, &setting).map_err(Failure::usage)?;
    let signals = StopSignals::install();
    let live = serve_live(&args.live, "kilobots evaluate", &cfg)?;
    let topics = TickTopics::of(swarm.len());
    if let Some(server) = &live {
        let sent = advertise_all(server, swarm.len())
            .and_then(|()| server.publish_latched(&Topic::Arena.name(), 0, &traffic::arena(cfg.sim.arena.size_m)));
        sent.map_err(Failure::runtime)?;
        server.announce();
        if !wait_for_watcher(server, &args.live, Topic::Markers, signals.cancel()) {
            return Ok(signals.exit_code().unwrap_or(ExitCode::FAILURE));
        }
    }
    println!(
        "evaluation  group_performance  mean_fitness  phototaxis  largest_cluster  clusters  light_distance_m  phototaxis_over_time  over_last_half"
    );
    let (mut photo, mut over_time, mut last_half) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..args.evaluations {
        let seed = EvaluationSeed { trial_seed: args.seed, index: k };
        let mut frames = Vec::new();
        let every = args.render_every;
        let link = cfg.metrics.cluster_link_m;
        let want = args.render.is_some() && k == 0;
        let mut shares = Vec::new();
        let outcome = evaluator
            .evaluate_observed(&swarm, seed, |sim| {
                let end = sim.tick() == sim.config().ticks;
                if want && (sim.tick() % every == 0 || end) {
                    frames.push(Frame::of(sim, link));
                }
                if sim.tick() % SHARE_EVERY == 0 || end {
                    shares.push((sim.tick(), sim.metrics().phototaxis_fraction));
                }
            })
            .map_err(Failure::usage)?;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let share = mean(&shares.iter().map(|s| s.1).collect::<Vec<_>>());
        // The samples from the middle tick on: whether a swarm stays with a
        // moving light, not only where it ends.
        let half = mean(&shares.iter().filter(|s| 2 * s.0 >= cfg.sim.ticks).map(|s| s.1).collect::<Vec<_>>());
        let m = outcome.metrics;
        let g = outcome.group_performance();
        println!(
            "{k:10}  {g:17.1}  {:12.2}  {:10.3}  {:15.3}  {:8}  {:16.3}  {share:20.3}  {half:14.3}",
            g / swarm.len() as f64,
            m.phototaxis_fraction,
            m.largest_cluster_fraction,
            m.clusters,
            m.mean_light_distance_m
        );
        photo.push(m.phototaxis_fraction);
        over_time.push(share);
        last_half.push(half);
        if let Some(server) = &live {
            let shown = ShownEvaluation { position: k as usize, swarm: swarm.clone(), seed };
            let pace = Pace { rate: args.live.pace(), cancel: signals.cancel() };
            let start = k * cfg.sim.ticks;
            match stream_evaluation(server, &topics, &cfg, setting, &shown, start, &pace, |_| Ok(())) {
                Ok(()) => {}
                Err(Stop::Cancelled) => return Ok(signals.exit_code().unwrap_or(ExitCode::FAILURE)),
                Err(Stop::Live(e)) => return Err(Failure::runtime(e)),
                Err(Stop::Evaluation(e)) => return Err(Failure::runtime(e)),
            }
        }
        if let Some(path) = args.render.as_ref().filter(|_| want) {
            kilobot_report::plot::render_gif(path, &frames, cfg.sim.arena.size_m, cfg.sim.robots.radius_m, 80)
                .map_err(|e| Failure::runtime(format!("writing {}: {e}", path.display())))?;
            eprintln!("wrote {} ({} frames)", path.display(), frames.len());
        }
    }
    if photo.len() > 1 {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        println!(
            "mean phototaxis fraction over {} evaluations: {:.3} (over time: {:.3}, over the last half: {:.3})",
            photo.len(),
            mean(&photo),
            mean(&over_time),
            mean(&last_half)
        );
    }
    Ok(ExitCode::SUCCESS)
}
