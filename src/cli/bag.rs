//! The commands about bags: `inspect` (what a bag holds, or what a killed
//! run's bag still holds) and `replay` (publish it on ROS 2, or draw it).

use kilobot_evolve::exit::{BadArgument, Failure};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// A bag folder (OUT/bag) or its .mcap file.
    pub bag: PathBuf,
    /// Also print the resolved config stored in the bag.
    #[arg(long)]
    pub config: bool,
    /// Read a cut-short bag (a killed run) record by record, up to its last complete chunk.
    #[arg(long)]
    pub recover: bool,
}

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// A bag folder (OUT/bag) or its .mcap file.
    pub bag: PathBuf,
    /// Write an animated GIF of the recorded poses.
    #[arg(long, required_unless_present = "publish")]
    pub render: Option<PathBuf>,
    /// Publish the bag's topics on ROS 2, with /clock.
    #[arg(long)]
    pub publish: bool,
    /// Playback speed for --publish: 1 is real time (sim time), 0 as fast as possible.
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Milliseconds to wait after creating the publishers, so that subscribers match.
    #[arg(long, default_value_t = 1500)]
    pub settle_ms: u64,
    /// Where DDS may talk, and whether secured (`--secure`: the enclave
    /// /kilobots/replay by default, made with `kilobots security create-enclave`).
    #[command(flatten)]
    pub reach: kilobot_ros::args::ReachArgs,
    /// Draw every this many recorded ticks.
    #[arg(long, default_value_t = 50)]
    pub every: usize,
}

pub fn inspect(args: InspectArgs) -> Result<ExitCode, Failure> {
    let read = if args.recover { kilobot_bag::recover(&args.bag) } else { kilobot_bag::inspect(&args.bag) };
    let info = read.map_err(|e| {
        let hint = if args.recover { "" } else { " (try --recover)" };
        Failure::usage(format!("{e}{hint}"))
    })?;
    let secs = info.end_ns.saturating_sub(info.start_ns) as f64 / 1e9;
    println!("bag: {}", args.bag.display());
    println!(
        "messages: {}  topics: {}  sim time: {:.1} s to {:.1} s ({secs:.1} s)",
        info.message_count,
        info.topics.len(),
        info.start_ns as f64 / 1e9,
        info.end_ns as f64 / 1e9
    );
    let width = info.topics.iter().map(|t| t.0.len()).max().unwrap_or(5);
    for (topic, ty, n) in &info.topics {
        println!("  {topic:width$}  {n:>9}  {ty}");
    }
    match (&info.config, args.config) {
        (Some(c), true) => println!("config:\n{c}"),
        (Some(c), false) => println!("config: {} lines stored (--config prints it)", c.lines().count()),
        (None, _) => println!("config: none stored"),
    }
    Ok(ExitCode::SUCCESS)
}

pub fn replay(args: ReplayArgs) -> Result<ExitCode, Failure> {
    if !(args.rate.is_finite() && args.rate >= 0.0) {
        return Err(Failure::usage(BadArgument::new("--rate", format!("must be a number >= 0, got {}", args.rate))));
    }
    if let Some(render) = &args.render {
        if render.extension().is_none_or(|e| e != "gif") {
            let why = format!("{} must end in .gif", render.display());
            return Err(Failure::usage(BadArgument::new("--render", why)));
        }
        if args.every == 0 {
            return Err(Failure::usage(BadArgument::new("--every", "must be at least 1")));
        }
        let n = kilobot_report::replay::render(&args.bag, render, args.every).map_err(Failure::usage)?;
        eprintln!("wrote {} ({n} frames)", render.display());
    }
    if args.publish {
        let security = args.reach.security().map_err(Failure::usage)?;
        let settle = Duration::from_millis(args.settle_ms);
        let n = kilobot_ros::replay::publish_bag(&args.bag, args.rate, settle, args.reach.reach(), &security)
            .map_err(Failure::usage)?;
        eprintln!("published {n} messages");
    }
    Ok(ExitCode::SUCCESS)
}
