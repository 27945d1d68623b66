//! The GA as a ROS 2 node: per generation it loads every LUT over set_lut,
//! calls /kilobots/evaluate, breeds; publishes nothing it does not write:
//! the same config.yaml, generations.csv, populations/ as `kilobots evolve`.
//! One setting per graph (the simulator and controllers score and drive with it).

use clap::Parser;
use kilobots::cli::{Bars, CommonArgs, GraphArgs, check_out, fail, overrides, resolve, summary};
use std::path::PathBuf;
use std::process::ExitCode;

/// The kilobots GA node: evolution over a running simulator and controllers.
#[derive(Parser, Debug)]
#[command(name = "ga_node", version)]
struct Args {
    /// A preset name or a YAML config file (the same as the other nodes').
    experiment: String,
    /// The one setting of this graph (default: the experiment's first).
    #[arg(long, short = 's')]
    setting: Option<String>,
    /// Output folder (default: results/<experiment name>).
    #[arg(long, short = 'o')]
    out: Option<PathBuf>,
    #[command(flatten)]
    graph: GraphArgs,
    /// What goes into OUT/bag, as recorded from DDS: none, stats, final, all or gens=LIST.
    #[arg(long, default_value = "final")]
    record: kilobots::record::RecordMode,
    #[command(flatten)]
    common: CommonArgs,
}

fn main() -> ExitCode {
    let args = Args::parse_from(kilobot_ros::args::strip_ros_args(std::env::args()));
    let prepared = (|| {
        let mut cfg = resolve(&args.experiment, &overrides(args.setting.iter().cloned().collect(), &args.common))?;
        if args.setting.is_none() {
            cfg.settings.truncate(1);
        }
        if cfg.settings.len() != 1 {
            return Err(format!("--setting: ga_node runs one setting per graph, got {}", cfg.settings.join(",")));
        }
        let external = args.graph.external(cfg.sim.robots.count)?;
        let out = args.out.clone().unwrap_or_else(|| PathBuf::from("results").join(&cfg.name));
        check_out(&out)?;
        Ok::<_, String>((cfg, external, out))
    })();
    let (cfg, external, out) = match prepared {
        Ok(p) => p,
        Err(e) => return fail(e),
    };
    let setting = cfg.parsed_settings()[0];
    let progress = Bars::new(cfg.trials, cfg.generations, args.common.quiet);
    let recording = match kilobots::ros::LiveRecording::start(&cfg, args.graph.reach(), &args.record, &out.join("bag"))
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: starting the recorder: {e}");
            return ExitCode::FAILURE;
        }
    };
    let results = kilobots::ros::run_setting_on_graph(
        &cfg,
        &setting,
        &external,
        args.graph.reach(),
        &progress,
        recording.as_ref(),
    );
    if let Some(r) = recording
        && let Err(e) = r.finish()
    {
        eprintln!("error: writing the bag: {e}");
        return ExitCode::FAILURE;
    }
    let results = match results {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };

    progress.finish();
    if let Err(e) = kilobots::output::write_all(&out, &cfg, &results) {
        eprintln!("error: writing results into {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    if !args.common.quiet {
        summary(&results);
    }
    ExitCode::SUCCESS
}
