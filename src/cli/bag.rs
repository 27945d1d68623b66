//! The commands about bags: `inspect` (what a bag holds, or what a killed
//! run's bag still holds) and `replay` (publish it on ROS 2, or draw it).

use kilobot_evolve::exit::{BadArgument, Failure, StopSignals};
use kilobot_live::play::{PlayError, PlayOptions, play_bag};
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
    #[arg(long, required_unless_present_any = ["publish", "foxglove"])]
    pub render: Option<PathBuf>,
    /// Publish the bag's topics on ROS 2, with /clock.
    #[arg(long)]
    pub publish: bool,
    /// Playback speed for --publish and --foxglove: 1 is real time (sim
    /// time), 0 as fast as possible (a Foxglove client's speed control
    /// changes it).
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Serve the bag to Foxglove or Lichtblick on a Foxglove WebSocket
    /// server at ADDR (default 127.0.0.1:8765; port 0 takes a free port),
    /// as a player: paused at the start until the client's playback bar
    /// plays it (or --autoplay), seekable, served until Ctrl-C (or
    /// --exit-at-end).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = kilobot_live::server::DEFAULT_ADDR)]
    pub foxglove: Option<std::net::SocketAddr>,
    /// With --foxglove: play at once rather than wait for the client's play.
    #[arg(long, requires = "foxglove")]
    pub autoplay: bool,
    /// With --foxglove: return once the bag has played, rather than serve on.
    #[arg(long, requires = "foxglove")]
    pub exit_at_end: bool,
    /// Milliseconds to wait after creating the publishers, so that subscribers match.
    #[arg(long, default_value_t = 1500)]
    pub settle_ms: u64,
    /// The middleware (`--rmw`), where DDS may talk or which Zenoh router to
    /// meet at, and whether secured (`--secure`: the enclave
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
        let settle = Duration::from_millis(args.settle_ms);
        let n = kilobot_ros::replay::publish_bag(&args.bag, args.rate, settle, &args.reach).map_err(Failure::usage)?;
        eprintln!("published {n} messages");
    }
    if let Some(addr) = args.foxglove {
        let signals = StopSignals::install();
        let opts = PlayOptions { rate: args.rate, paused: !args.autoplay, linger: !args.exit_at_end };
        let said = |server: &kilobot_live::LiveServer| {
            let how = if args.autoplay { "playing" } else { "paused: press play in the client" };
            eprintln!("Foxglove: open a Foxglove WebSocket connection to {} ({how}; Ctrl-C to stop)", server.url());
        };
        let cancel = signals.cancel();
        let n = play_bag(&args.bag, addr, &opts, said, || cancel.is_cancelled()).map_err(|e| match e {
            PlayError::Bag(e) => Failure::usage(e),
            live => Failure::runtime(live),
        })?;
        eprintln!("played {n} messages");
    }
    Ok(ExitCode::SUCCESS)
}
