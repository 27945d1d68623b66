//! A live evolution in Foxglove. The run evaluates many swarms at once and
//! far faster than real time; what a person can follow is one swarm at a
//! watchable pace, beside the statistics of every generation as it ends.
//! So [`Watch`] publishes each generation's `/ga/generation` and
//! `/ga/population` as soon as it is scored, and on a thread of its own
//! runs again, from its seed, the shown evaluation of a generation (the
//! one the snapshots draw and the bag records) and streams its traffic at
//! `--foxglove-rate` simulated seconds per second: by default the newest
//! generation finished, each time the one before has played.
//!
//! The evolution never waits for it: it hears of a generation through a
//! channel and re-runs evaluations on its own copy of the config, so the
//! run's results are the same with or without a client.

use crate::server::{LiveError, LiveServer};
use crate::stream::{Pace, Stop, TickTopics, advertise_all, stream_evaluation};
use foxglove::websocket::StatusLevel;
use kilobot_evolve::generation::shown_evaluation;
use kilobot_evolve::{Cancel, ExperimentConfig, GenerationRecord, Individual, Progress, Setting};
use kilobot_msgs::topics::Topic;
use kilobot_ros::graph::{generation_stats, population_msg};
use kilobot_ros::record::Timeline;
use kilobot_ros::traffic;
use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often the live view's counts go out on /kilobots/diagnostics while it streams.
pub const DIAGNOSTICS_EVERY: Duration = Duration::from_secs(1);

/// Which evaluations a live evolution streams.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Show {
    /// The newest generation finished, each time the one before has played.
    #[default]
    Latest,
    /// Each trial's final generation, as `--record final` records it.
    Final,
    /// None: the statistics and populations of every generation only.
    Stats,
}

/// `--foxglove [ADDR]`: a Foxglove WebSocket server for the command.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ServeArgs {
    /// Serve it live to Foxglove or Lichtblick (open a Foxglove WebSocket
    /// connection to ws://ADDR); ADDR defaults to 127.0.0.1:8765, port 0
    /// takes a free port. Another interface than loopback only when named.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = crate::server::DEFAULT_ADDR)]
    pub foxglove: Option<SocketAddr>,
    /// Messages the server holds for each client (default: 4096, or eight
    /// ticks' messages where that is more): a client that falls further
    /// behind loses the oldest, and one that stops reading is
    /// disconnected once as many control messages (the server's time, 50 a
    /// second) wait for it.
    #[arg(long, value_name = "N", requires = "foxglove", value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub foxglove_backlog: Option<u32>,
}

/// `--foxglove [ADDR]` and how evaluations are streamed on it.
#[derive(clap::Args, Debug, Clone)]
pub struct FoxgloveArgs {
    #[command(flatten)]
    pub serve: ServeArgs,
    /// Simulated seconds streamed per wall-clock second (10: a 500 s
    /// evaluation plays in 50 s); 0 streams as fast as it is simulated
    /// (a client that cannot keep up loses messages).
    #[arg(long, value_name = "X", default_value_t = 10.0)]
    pub foxglove_rate: f64,
    /// Start only once a client subscribes to /ga/generation (the plots of
    /// docs/foxglove/kilobots.json do), so that it sees every message.
    #[arg(long)]
    pub foxglove_wait: bool,
}

impl FoxgloveArgs {
    /// The flags checked: the rate a finite number >= 0, --foxglove-wait
    /// only with --foxglove. Errors name the flag.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !(self.foxglove_rate.is_finite() && self.foxglove_rate >= 0.0) {
            return Err(("--foxglove-rate", format!("{} is not a rate >= 0", self.foxglove_rate)));
        }
        if self.serve.foxglove.is_none() && self.foxglove_wait {
            return Err(("--foxglove", "--foxglove-wait needs --foxglove [ADDR]".into()));
        }
        Ok(())
    }

    /// The pace of a stream: None for as fast as it goes.
    pub fn pace(&self) -> Option<f64> {
        (self.foxglove_rate > 0.0).then_some(self.foxglove_rate)
    }
}

/// A finished generation, as the evolution reports it.
struct Finished {
    record: GenerationRecord,
    population: Vec<Individual>,
}

/// A run's live view: give it to the run as a [`Progress`], then
/// [`Watch::finish`] it once the run has ended.
pub struct Watch {
    server: Arc<LiveServer>,
    sender: Mutex<Option<Sender<Finished>>>,
    thread: Option<JoinHandle<Result<(), LiveError>>>,
}

impl Watch {
    /// Starts streaming `cfg`'s run on `server` as `args` ask, the
    /// evaluations `show` names; `cancel` (the run's stop flag) ends a
    /// stream at once. Every topic of the bag is advertised at once,
    /// /ga/generation last.
    pub fn start(
        server: Arc<LiveServer>,
        cfg: &ExperimentConfig,
        args: &FoxgloveArgs,
        show: Show,
        cancel: &Cancel,
    ) -> Result<Watch, LiveError> {
        advertise_all(&server, cfg.sim.robots.count)?;
        let (sender, events) = mpsc::channel();
        let streamer = Streamer {
            server: server.clone(),
            cfg: cfg.clone(),
            order: cfg.trial_order(),
            timeline: Timeline::of(cfg),
            show,
            pace: args.pace(),
            cancel: cancel.clone(),
            topics: TickTopics::of(cfg.sim.robots.count),
            streamed: 0,
        };
        let thread = std::thread::Builder::new()
            .name("foxglove stream".into())
            .spawn(move || streamer.run(events))
            .expect("a thread can start");
        Ok(Watch { server, sender: Mutex::new(Some(sender)), thread: Some(thread) })
    }

    /// The server it streams on.
    pub fn server(&self) -> &LiveServer {
        &self.server
    }

    /// Ends the view once the run has ended: the evaluation being streamed
    /// plays to its end (with `final`, every trial's final generation
    /// not yet played), unless the run's stop flag is raised.
    pub fn finish(mut self) -> Result<(), LiveError> {
        self.sender.lock().unwrap().take();
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            None => Ok(()),
        }
    }
}

impl Progress for Watch {
    fn population_done(&self, record: &GenerationRecord, population: &[Individual]) {
        if let Some(s) = self.sender.lock().unwrap().as_ref() {
            // A send fails only once the stream has stopped on an error, which `finish` reports.
            let _ = s.send(Finished { record: record.clone(), population: population.to_vec() });
        }
    }
}

/// The thread that publishes what the run reports and streams evaluations.
struct Streamer {
    server: Arc<LiveServer>,
    cfg: ExperimentConfig,
    order: Vec<(Setting, usize)>,
    timeline: Timeline,
    show: Show,
    pace: Option<f64>,
    cancel: Cancel,
    topics: TickTopics,
    /// Evaluations streamed so far.
    streamed: u64,
}

/// What is waiting to be streamed.
#[derive(Default)]
struct Queue {
    /// With `latest`: the newest generation finished, if not streamed yet.
    latest: Option<Finished>,
    /// With `final`: final generations in the order they finished.
    finals: VecDeque<Finished>,
    /// Whether the run has ended (no more generations will come).
    ended: bool,
}

impl Streamer {
    fn run(mut self, events: Receiver<Finished>) -> Result<(), LiveError> {
        self.server.publish_latched(&Topic::Arena.name(), 0, &traffic::arena(self.cfg.sim.arena.size_m))?;
        let mut queue = Queue::default();
        loop {
            if self.cancel.is_cancelled() {
                return Ok(());
            }
            let next = match self.show {
                Show::Latest => queue.latest.take(),
                Show::Final => queue.finals.pop_front(),
                Show::Stats => None,
            };
            // After the run, only what `final` still has to play.
            let next = next.filter(|_| !(queue.ended && self.show == Show::Latest));
            match next {
                Some(f) => self.stream(&f, &events, &mut queue)?,
                None if queue.ended => return Ok(()),
                None => match events.recv_timeout(Duration::from_millis(200)) {
                    Ok(f) => self.take(f, &mut queue)?,
                    Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => queue.ended = true,
                },
            }
        }
    }

    /// Publishes a finished generation's statistics and population and queues it.
    fn take(&self, f: Finished, queue: &mut Queue) -> Result<(), LiveError> {
        let r = &f.record;
        let Some(position) = self.order.iter().position(|&(s, t)| s == r.setting && t == r.trial) else {
            return Ok(());
        };
        let end = self.timeline.generation_end_ns(position, r.generation);
        self.server.publish(&Topic::Generation.name(), end, &generation_stats(r))?;
        let pop = population_msg(r.setting, r.trial, r.generation, &f.population);
        self.server.publish(&Topic::Population.name(), end, &pop)?;
        match self.show {
            Show::Latest => queue.latest = Some(f),
            Show::Final if r.generation + 1 == self.cfg.generations => queue.finals.push_back(f),
            _ => {}
        }
        Ok(())
    }

    /// Publishes what the run reported meanwhile, without waiting.
    fn drain(&self, events: &Receiver<Finished>, queue: &mut Queue) -> Result<(), LiveError> {
        loop {
            match events.try_recv() {
                Ok(f) => self.take(f, queue)?,
                Err(mpsc::TryRecvError::Empty) => return Ok(()),
                Err(mpsc::TryRecvError::Disconnected) => {
                    queue.ended = true;
                    return Ok(());
                }
            }
        }
    }

    /// Streams the shown evaluation of `f`'s generation at the pace asked.
    fn stream(&mut self, f: &Finished, events: &Receiver<Finished>, queue: &mut Queue) -> Result<(), LiveError> {
        let r = &f.record;
        let Some(position) = self.order.iter().position(|&(s, t)| s == r.setting && t == r.trial) else {
            return Ok(());
        };
        let trial_seed = kilobot_evolve::trial_seed(self.cfg.seed, r.trial);
        let shown = shown_evaluation(&self.cfg, &f.population, trial_seed, r.generation);
        let start = self.timeline.shown_start(position, r.generation, shown.position);
        self.server.status(
            StatusLevel::Info,
            format!(
                "showing setting {} trial {} generation {} (best fitness {:.3})",
                r.setting, r.trial, r.generation, r.best_fitness
            ),
        );
        let pace = Pace { rate: self.pace, cancel: &self.cancel };
        let mut reported = Instant::now();
        let result =
            stream_evaluation(&self.server, &self.topics, &self.cfg, r.setting, &shown, start, &pace, |tick| {
                if reported.elapsed() >= DIAGNOSTICS_EVERY {
                    reported = Instant::now();
                    self.diagnostics(tick)?;
                }
                self.drain(events, queue)
            });
        self.streamed += 1;
        self.diagnostics(start + self.cfg.sim.ticks)?;
        match result {
            Ok(()) | Err(Stop::Cancelled) => Ok(()),
            Err(Stop::Live(e)) => Err(e),
            Err(Stop::Evaluation(e)) => {
                self.server.status(StatusLevel::Error, format!("re-running an evaluation to show it: {e}"));
                Ok(())
            }
        }
    }

    /// The server's own counts on /kilobots/diagnostics, every
    /// [`DIAGNOSTICS_EVERY`] while an evaluation streams and after it.
    fn diagnostics(&self, tick: u64) -> Result<(), LiveError> {
        let (dropped, stalled) = self.server.losses();
        let rows = [
            ("clients connected", self.server.clients()),
            ("evaluations streamed", self.streamed),
            ("messages published", self.server.published()),
            ("messages dropped for clients that did not keep up", dropped),
            ("clients disconnected for not reading", stalled),
        ];
        let msg = kilobot_msgs::Diagnostics {
            tick,
            dropped_topics: rows.iter().map(|_| "(Foxglove)".to_string()).collect(),
            dropped_reasons: rows.iter().map(|(r, _)| r.to_string()).collect(),
            dropped_counts: rows.iter().map(|&(_, n)| n).collect(),
        };
        self.server.publish(&Topic::Diagnostics.name(), kilobot_msgs::tick_ns(tick, self.cfg.sim.tick_s), &msg)
    }
}
