//! The evolution over the ROS 2 graph: the same GA and the same
//! evaluations as the embedded run, with the simulator and the controllers
//! as ROS 2 nodes (in this process or in others).

use crate::evolve::{EvaluationBackend, EvolveError, Progress, TrialResult, run_trial_with};
use crate::experiment::ExperimentConfig;
use crate::setting::Setting;
use ga_node::Genome;
use kilobot_ros::client::{GraphClient, StatsPublisher};
use kilobot_ros::controller_node::ControllerHost;
use kilobot_ros::net::{Reach, context};
use kilobot_ros::sim_node::{SimNode, SimNodeOptions};
use kilobot_sim_node::{EvaluationMetrics, EvaluationOutcome, EvaluationSeed, Simulation};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

fn transport(e: impl std::fmt::Display) -> EvolveError {
    EvolveError::Transport(e.to_string())
}

/// Evaluations on a running graph: LUTs loaded over `set_lut` (only where
/// they changed), then one `evaluate` call.
pub struct RosBackend {
    client: GraphClient,
    fingerprint: String,
    loaded: Vec<Option<Genome>>,
    /// Robots that lost ticks, summed over the run: a non-zero count means
    /// the run is not deterministic and says so.
    pub missed_ticks: u64,
}

impl RosBackend {
    pub fn new(client: GraphClient, robots: usize, fingerprint: String) -> RosBackend {
        RosBackend { client, fingerprint, loaded: vec![None; robots], missed_ticks: 0 }
    }
}

impl EvaluationBackend for RosBackend {
    fn evaluate(&mut self, swarm: &[Genome], seed: EvaluationSeed) -> Result<EvaluationOutcome, EvolveError> {
        for i in self.client.lut_robots() {
            if self.loaded[i].as_ref() != Some(&swarm[i]) {
                self.client.set_lut(i, &swarm[i]).map_err(transport)?;
                self.loaded[i] = Some(swarm[i].clone());
            }
        }
        let r = self.client.evaluate(seed.trial_seed, seed.index, &self.fingerprint).map_err(transport)?;
        let missed: u64 = r.missed_ticks.iter().map(|&m| m as u64).sum();
        if missed > 0 {
            eprintln!("warning: evaluation {} lost {missed} robot-ticks to the lockstep timeout", seed.index);
            self.missed_ticks += missed;
        }
        Ok(EvaluationOutcome {
            fitness: r.fitness,
            metrics: EvaluationMetrics {
                mean_light_distance_m: r.mean_light_distance_m,
                phototaxis_fraction: r.phototaxis_fraction,
                clusters: r.clusters as usize,
                largest_cluster_fraction: r.largest_cluster_fraction,
            },
        })
    }
}

pub fn generation_stats(g: &crate::evolve::GenerationRecord) -> kilobot_msgs::GenerationStats {
    kilobot_msgs::GenerationStats {
        setting: g.setting.clone(),
        trial: g.trial as u32,
        generation: g.generation as u32,
        group_performance: g.group_performance,
        best_fitness: g.best_fitness,
        mean_fitness: g.mean_fitness,
        mean_left: g.mean_left,
        mean_right: g.mean_right,
        mean_light_distance_m: g.metrics.mean_light_distance_m,
        phototaxis_fraction: g.metrics.phototaxis_fraction,
        clusters: g.metrics.clusters,
        largest_cluster_fraction: g.metrics.largest_cluster_fraction,
    }
}

/// One generation's LUTs and fitness as a /ga/population message.
pub fn population_msg(
    setting: &str,
    trial: usize,
    generation: usize,
    pop: &[crate::evolve::Individual],
) -> kilobot_msgs::Population {
    kilobot_msgs::Population {
        setting: setting.to_string(),
        trial: trial as u32,
        generation: generation as u32,
        genome_len: pop.first().map_or(0, |i| i.genes.len()) as u32,
        genes: pop.iter().flat_map(|i| i.genes.iter().copied()).collect(),
        fitness: pop.iter().map(|i| i.fitness).collect(),
    }
}

/// A digest of everything the simulator's evaluations depend on (the
/// simulation, metrics and fitness config and the setting's situation
/// index), so that a simulator and a GA started with different flags say so
/// instead of silently disagreeing.
pub fn fingerprint(cfg: &ExperimentConfig, setting: &Setting) -> String {
    let text = format!(
        "{}{}{}{}",
        serde_yaml::to_string(&cfg.sim).unwrap_or_default(),
        serde_yaml::to_string(&cfg.metrics).unwrap_or_default(),
        serde_yaml::to_string(&cfg.fitness).unwrap_or_default(),
        serde_yaml::to_string(&cfg.index(setting)).unwrap_or_default()
    );
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The simulation a simulator node runs for `setting` of `cfg`.
pub fn simulation(cfg: &ExperimentConfig, setting: &Setting) -> Result<Simulation, EvolveError> {
    Ok(cfg.simulation(setting)?)
}

/// Robots that get a LUT controller: all but `external`.
pub fn lut_robots(cfg: &ExperimentConfig, external: &[usize]) -> Vec<usize> {
    (0..cfg.sim.robots.count).filter(|i| !external.contains(i)).collect()
}

/// Runs the trials of one setting against a graph that is already running elsewhere.
pub fn run_setting_on_graph(
    cfg: &ExperimentConfig,
    setting: &Setting,
    external: &[usize],
    reach: Reach,
    progress: &dyn Progress,
    recording: Option<&LiveRecording>,
) -> Result<Vec<TrialResult>, EvolveError> {
    let ctx = context(reach).map_err(transport)?;
    let client = GraphClient::new(&ctx, &lut_robots(cfg, external)).map_err(transport)?;
    let stats = StatsPublisher::new(&ctx).map_err(transport)?;
    let mut backend = RosBackend::new(client, cfg.sim.robots.count, fingerprint(cfg, setting));
    let mut out = Vec::new();
    for trial in 0..cfg.trials {
        if let Some(rec) = recording {
            rec.before_generation(0, cfg.generations).map_err(transport)?;
        }
        let r = run_trial_with(cfg, setting, trial, &mut backend, |g| {
            progress.generation_done(g);
            if let Err(e) = stats.publish(generation_stats(g)) {
                eprintln!("warning: {e}");
            }
            if let Some(rec) = recording
                && let Err(e) =
                    rec.write_direct("/ga/generation", "kilobot_msgs/msg/GenerationStats", &generation_stats(g))
            {
                eprintln!("warning: recording: {e}");
            }
            if let Some(rec) = recording
                && let Err(e) = rec.before_generation(g.generation + 1, cfg.generations)
            {
                eprintln!("warning: recording: {e}");
            }
        })?;
        if r.generations.is_empty() {
            break; // interrupted before this trial began
        }
        for (g, pop) in r.history.iter().enumerate() {
            let msg = population_msg(&r.setting, r.trial, g, pop);
            if let Some(rec) = recording
                && let Err(e) = rec.write_direct("/ga/population", "kilobot_msgs/msg/Population", &msg)
            {
                eprintln!("warning: recording: {e}");
            }
            if let Err(e) = stats.publish_population(msg) {
                eprintln!("warning: {e}");
            }
        }
        progress.trial_done(&r);
        out.push(r);
    }
    Ok(out)
}

/// Records a running graph's traffic into a bag, as it crosses DDS: the GA
/// statistics and LUTs always, the lockstep traffic only in the
/// generations the record mode names (switched between generations).
pub struct LiveRecording {
    recorder: Arc<std::sync::Mutex<DdsRecorder>>,
    traffic: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
    mode: crate::record::RecordMode,
}

impl LiveRecording {
    /// Starts recording into `bag_dir`; None when `mode` records nothing.
    pub fn start(
        cfg: &ExperimentConfig,
        reach: Reach,
        mode: &crate::record::RecordMode,
        bag_dir: &std::path::Path,
    ) -> Result<Option<LiveRecording>, String> {
        if *mode == crate::record::RecordMode::None {
            return Ok(None);
        }
        let ctx = context(reach).map_err(|e| e.to_string())?;
        let mut rec = {
            // The GA's own topics are written directly (write_direct), not subscribed.
            let topics: Vec<(String, String)> =
                graph_topics(cfg.sim.robots.count).into_iter().filter(|(t, _)| !t.starts_with("/ga/")).collect();
            DdsRecorder::new(&ctx, &topics, bag_dir, &cfg.to_yaml(), cfg.sim.tick_s)?
        };
        let traffic = Arc::new(AtomicBool::new(false));
        rec.traffic = Some(traffic.clone());
        let recorder = Arc::new(std::sync::Mutex::new(rec));
        let stop = Arc::new(AtomicBool::new(false));
        let (r, s) = (recorder.clone(), stop.clone());
        let thread = std::thread::spawn(move || {
            let _ctx = ctx;
            while !s.load(Ordering::Relaxed) {
                let n = r
                    .lock()
                    .map(|mut r| {
                        r.drain().unwrap_or_else(|e| {
                            eprintln!("warning: recording: {e}");
                            0
                        })
                    })
                    .unwrap_or(0);
                if n == 0 {
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
            }
        });
        Ok(Some(LiveRecording { recorder, traffic, stop, thread: Some(thread), mode: mode.clone() }))
    }

    /// Called before generation `g` starts: lets the previous generation's
    /// last messages arrive and drains them, then switches traffic recording
    /// on or off for generation g.
    pub fn before_generation(&self, g: usize, generations: usize) -> Result<(), String> {
        std::thread::sleep(std::time::Duration::from_millis(100));
        self.recorder.lock().map_err(|_| "the recorder thread panicked".to_string())?.drain()?;
        self.traffic.store(g < generations && self.mode.traffic_of(g, generations), Ordering::Relaxed);
        Ok(())
    }

    /// Writes a message this process publishes itself (the GA's statistics
    /// and LUTs) straight into the bag, at the sim time last seen on /clock:
    /// it cannot be lost to a subscription that has not matched yet.
    pub fn write_direct<T: serde::Serialize>(&self, topic: &str, ros_type: &str, msg: &T) -> Result<(), String> {
        let mut r = self.recorder.lock().map_err(|_| "the recorder thread panicked".to_string())?;
        r.drain()?;
        let t = r.clock_ns;
        r.bag.write(topic, ros_type, t, msg).map_err(|e| e.to_string())
    }

    /// Stops recording and writes the bag's summary and metadata.yaml.
    pub fn finish(mut self) -> Result<(), String> {
        std::thread::sleep(std::time::Duration::from_millis(200));
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.join().map_err(|_| "the recorder thread panicked".to_string())?;
        }
        let rec = Arc::try_unwrap(self.recorder).map_err(|_| "the recorder is still in use".to_string())?;
        rec.into_inner().map_err(|_| "the recorder thread panicked".to_string())?.finish()
    }
}

/// Stops the node threads when dropped.
struct Nodes {
    stop: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<Result<(), String>>>,
}

impl Nodes {
    fn finish(mut self) -> Result<(), EvolveError> {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            t.join().map_err(|_| transport("a node thread panicked"))?.map_err(transport)?;
        }
        Ok(())
    }
}

impl Drop for Nodes {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// Starts a simulator node and a controller host (for all robots but
/// `external`) on threads of this process, each on its own participant.
fn start_graph(
    cfg: &ExperimentConfig,
    setting: &Setting,
    external: &[usize],
    reach: Reach,
) -> Result<Nodes, EvolveError> {
    let stop = Arc::new(AtomicBool::new(false));
    let sim = simulation(cfg, setting)?;
    let opts = SimNodeOptions { fingerprint: fingerprint(cfg, setting), ..SimNodeOptions::default() };
    let (s1, s2) = (stop.clone(), stop.clone());
    let sim_thread = std::thread::spawn(move || -> Result<(), String> {
        let ctx = context(reach).map_err(|e| e.to_string())?;
        let mut node = SimNode::new(&ctx, sim, opts).map_err(|e| e.to_string())?;
        node.spin(&s1).map_err(|e| e.to_string())
    });
    let robots = lut_robots(cfg, external);
    let index = cfg.index(setting);
    let ctl_thread = std::thread::spawn(move || -> Result<(), String> {
        let ctx = context(reach).map_err(|e| e.to_string())?;
        let mut host = ControllerHost::new(&ctx, &robots, index).map_err(|e| e.to_string())?;
        host.spin(&s2).map_err(|e| e.to_string())
    });
    Ok(Nodes { stop, threads: vec![sim_thread, ctl_thread] })
}

/// `kilobots evolve --transport ros2`: for each setting, the whole graph in
/// this process (simulator, controllers, GA), one trial after the other.
pub fn run_experiment_in_process_graph(
    cfg: &ExperimentConfig,
    external: &[usize],
    reach: Reach,
    progress: &dyn Progress,
    recording: Option<&LiveRecording>,
) -> Result<Vec<TrialResult>, EvolveError> {
    let mut all = Vec::new();
    for setting in cfg.parsed_settings() {
        let nodes = start_graph(cfg, &setting, external, reach)?;
        let results = run_setting_on_graph(cfg, &setting, external, reach, progress, recording);
        nodes.finish()?;
        all.extend(results?);
    }
    Ok(all)
}

/// A message type we publish, record and replay, as a publisher that takes CDR bytes.
trait CdrPublisher {
    fn publish_cdr(&self, data: &[u8]) -> Result<(), String>;
}

struct Typed<T: serde::Serialize>(ros2_client::Publisher<T>);

impl<T: serde::Serialize + serde::de::DeserializeOwned + std::fmt::Debug> CdrPublisher for Typed<T> {
    fn publish_cdr(&self, data: &[u8]) -> Result<(), String> {
        let msg: T = crate::bag::decode(data)?;
        self.0.publish(msg).map_err(|e| format!("publishing: {e:?}"))
    }
}

/// `pkg`, `Type` of `pkg/msg/Type`.
fn split_type(ros_type: &str) -> Option<(&str, &str)> {
    let (pkg, rest) = ros_type.split_once('/')?;
    Some((pkg, rest.strip_prefix("msg/")?))
}

fn ros_name(topic: &str) -> Result<ros2_client::Name, String> {
    let (ns, base) = topic.rsplit_once('/').ok_or_else(|| format!("topic '{topic}' has no '/'"))?;
    ros2_client::Name::new(if ns.is_empty() { "/" } else { ns }, base).map_err(|e| format!("topic '{topic}': {e:?}"))
}

/// The DDS topic of one of our bag topics: latched for the arena, else
/// reliable and deep enough that nothing is lost while a recorder drains
/// (ROS2_NOTES: a reliable reader silently drops beyond its cache).
fn bag_topic(
    node: &mut ros2_client::Node,
    topic: &str,
    ros_type: &str,
) -> Result<ros2_client::dds::rustdds::Topic, String> {
    let (pkg, ty) = split_type(ros_type).ok_or_else(|| format!("{topic}: type '{ros_type}' is not pkg/msg/Type"))?;
    let qos = if topic == "/kilobots/arena" {
        kilobot_ros::qos::latched()
    } else {
        kilobot_ros::qos::reliable(kilobot_ros::qos::STREAM_DEPTH * 10)
    };
    node.create_topic(&ros_name(topic)?, ros2_client::MessageTypeName::new(pkg, ty), &qos)
        .map_err(|e| format!("{topic}: {e:?}"))
}

/// A publisher of `ros_type` on `topic`, for every type a bag of ours holds.
fn cdr_publisher(node: &mut ros2_client::Node, topic: &str, ros_type: &str) -> Result<Box<dyn CdrPublisher>, String> {
    use kilobot_msgs as w;
    let t = bag_topic(node, topic, ros_type)?;
    macro_rules! typed {
        ($t:ty) => {
            Box::new(Typed::<$t>(node.create_publisher(&t, None).map_err(|e| format!("{topic}: {e:?}"))?))
        };
    }
    Ok(match ros_type {
        "rosgraph_msgs/msg/Clock" => typed!(w::Clock),
        "geometry_msgs/msg/PoseArray" => typed!(w::PoseArray),
        "visualization_msgs/msg/MarkerArray" => typed!(w::MarkerArray),
        "kilobot_msgs/msg/LightReading" => typed!(w::LightReading),
        "kilobot_msgs/msg/Neighbours" => typed!(w::Neighbours),
        "kilobot_msgs/msg/MotorCommand" => typed!(w::MotorCommand),
        "kilobot_msgs/msg/GenerationStats" => typed!(w::GenerationStats),
        "kilobot_msgs/msg/Diagnostics" => typed!(w::Diagnostics),
        "kilobot_msgs/msg/Lights" => typed!(w::Lights),
        "kilobot_msgs/msg/Population" => typed!(w::Population),
        other => return Err(format!("{topic}: cannot replay type {other}")),
    })
}

/// `kilobots replay BAG --publish`: every message of the bag on its topic,
/// paced by its log time divided by `rate` (0: as fast as possible), with
/// /clock published from the log time when the bag has no /clock of its
/// own, as `ros2 bag play --clock` does. Publishers are created first and
/// given `settle` to match, since DDS drops what is published before.
pub fn publish_bag(bag: &std::path::Path, rate: f64, settle: std::time::Duration, reach: Reach) -> Result<u64, String> {
    let bytes = crate::bag::read_mcap(bag)?;
    let info = crate::bag::inspect(bag)?;
    let ctx = context(reach).map_err(|e| e.to_string())?;
    let mut node = ctx
        .new_node(
            ros2_client::NodeName::new("/", "kilobots_replay").map_err(|e| format!("{e:?}"))?,
            ros2_client::NodeOptions::new().enable_rosout(false),
        )
        .map_err(|e| format!("{e:?}"))?;
    let mut pubs = std::collections::BTreeMap::new();
    for (topic, ty, _) in &info.topics {
        pubs.insert(topic.clone(), cdr_publisher(&mut node, topic, ty)?);
    }
    let own_clock = pubs.contains_key("/clock");
    let clock = if own_clock { None } else { Some(cdr_publisher(&mut node, "/clock", "rosgraph_msgs/msg/Clock")?) };
    std::thread::sleep(settle);
    let start = std::time::Instant::now();
    let mut sent = 0u64;
    let mut last_clock = None;
    for m in mcap::MessageStream::new(&bytes).map_err(|e| format!("not a readable MCAP file: {e}"))? {
        let m = m.map_err(|e| format!("reading the bag: {e}"))?;
        if rate > 0.0 {
            let due = std::time::Duration::from_secs_f64((m.log_time - info.start_ns) as f64 / 1e9 / rate);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        if let Some(c) = &clock
            && last_clock != Some(m.log_time)
        {
            let t = kilobot_msgs::Clock {
                clock: kilobot_msgs::Time {
                    sec: (m.log_time / 1_000_000_000) as i32,
                    nanosec: (m.log_time % 1_000_000_000) as u32,
                },
            };
            let mut data = vec![0, 1, 0, 0];
            data.extend(cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&t).map_err(|e| e.to_string())?);
            c.publish_cdr(&data)?;
            last_clock = Some(m.log_time);
        }
        pubs[&m.channel.topic].publish_cdr(&m.data)?;
        sent += 1;
    }
    // Give reliable readers a moment to fetch the last samples before the writers go.
    std::thread::sleep(settle);
    Ok(sent)
}

/// A subscription that hands over what it received as CDR bytes, with the
/// message's own time when it carries one.
trait CdrTake: Send {
    fn take_cdr(&self, tick_s: f64) -> Result<Option<(Vec<u8>, Option<u64>)>, String>;
}

struct TypedSub<T> {
    sub: ros2_client::Subscription<T>,
    time: fn(&T, f64) -> Option<u64>,
}

impl<T: serde::Serialize + serde::de::DeserializeOwned + Send + 'static> CdrTake for TypedSub<T> {
    fn take_cdr(&self, tick_s: f64) -> Result<Option<(Vec<u8>, Option<u64>)>, String> {
        match self.sub.take().map_err(|e| format!("{e:?}"))? {
            None => Ok(None),
            Some((msg, _)) => {
                let mut data = vec![0, 1, 0, 0];
                data.extend(cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&msg).map_err(|e| e.to_string())?);
                Ok(Some((data, (self.time)(&msg, tick_s))))
            }
        }
    }
}

fn tick_ns(tick: u64, tick_s: f64) -> Option<u64> {
    Some((tick as f64 * tick_s * 1e9).round() as u64)
}

fn stamp_ns(t: &kilobot_msgs::Time) -> Option<u64> {
    Some(t.sec as u64 * 1_000_000_000 + t.nanosec as u64)
}

fn cdr_subscription(node: &mut ros2_client::Node, topic: &str, ros_type: &str) -> Result<Box<dyn CdrTake>, String> {
    use kilobot_msgs as w;
    let t = bag_topic(node, topic, ros_type)?;
    macro_rules! typed {
        ($t:ty, $time:expr) => {
            Box::new(TypedSub::<$t> {
                sub: node.create_subscription(&t, None).map_err(|e| format!("{topic}: {e:?}"))?,
                time: $time,
            })
        };
    }
    Ok(match ros_type {
        "rosgraph_msgs/msg/Clock" => typed!(w::Clock, |m, _| stamp_ns(&m.clock)),
        "geometry_msgs/msg/PoseArray" => typed!(w::PoseArray, |m, _| stamp_ns(&m.header.stamp)),
        "visualization_msgs/msg/MarkerArray" => {
            typed!(w::MarkerArray, |m, _| m.markers.first().and_then(|k| stamp_ns(&k.header.stamp)))
        }
        "kilobot_msgs/msg/LightReading" => typed!(w::LightReading, |m, s| tick_ns(m.tick, s)),
        "kilobot_msgs/msg/Neighbours" => typed!(w::Neighbours, |m, s| tick_ns(m.tick, s)),
        "kilobot_msgs/msg/MotorCommand" => typed!(w::MotorCommand, |m, s| tick_ns(m.tick, s)),
        "kilobot_msgs/msg/Lights" => typed!(w::Lights, |m, s| tick_ns(m.tick, s)),
        "kilobot_msgs/msg/Diagnostics" => typed!(w::Diagnostics, |m, s| tick_ns(m.tick, s)),
        "kilobot_msgs/msg/GenerationStats" => typed!(w::GenerationStats, |_, _| None),
        "kilobot_msgs/msg/Population" => typed!(w::Population, |_, _| None),
        other => return Err(format!("{topic}: cannot record type {other}")),
    })
}

/// The topics of a graph of `robots` robots, with their types.
pub fn graph_topics(robots: usize) -> Vec<(String, String)> {
    let mut t: Vec<(String, String)> = [
        ("/clock", "rosgraph_msgs/msg/Clock"),
        ("/kilobots/poses", "geometry_msgs/msg/PoseArray"),
        ("/kilobots/markers", "visualization_msgs/msg/MarkerArray"),
        ("/kilobots/arena", "visualization_msgs/msg/MarkerArray"),
        ("/kilobots/lights", "kilobot_msgs/msg/Lights"),
        ("/kilobots/diagnostics", "kilobot_msgs/msg/Diagnostics"),
        ("/ga/generation", "kilobot_msgs/msg/GenerationStats"),
        ("/ga/population", "kilobot_msgs/msg/Population"),
    ]
    .iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    for i in 0..robots {
        t.push((format!("/kilobot_{i}/light"), "kilobot_msgs/msg/LightReading".into()));
        t.push((format!("/kilobot_{i}/neighbours"), "kilobot_msgs/msg/Neighbours".into()));
        t.push((format!("/kilobot_{i}/motor_cmd"), "kilobot_msgs/msg/MotorCommand".into()));
    }
    t
}

/// Records what crosses DDS on `topics` into a bag: each message with its
/// own sim time where it carries one (a tick or a stamp), else the last
/// /clock seen. What a live graph or a replay publishes, as received.
pub struct DdsRecorder {
    _node: ros2_client::Node,
    subs: Vec<(String, String, Box<dyn CdrTake>)>,
    bag: crate::bag::Bag,
    tick_s: f64,
    clock_ns: u64,
    /// When set and false, lockstep traffic (everything but /ga/*, the
    /// arena and diagnostics) is read and dropped.
    pub traffic: Option<Arc<AtomicBool>>,
}

impl DdsRecorder {
    pub fn new(
        ctx: &ros2_client::Context,
        topics: &[(String, String)],
        bag_dir: &std::path::Path,
        config_yaml: &str,
        tick_s: f64,
    ) -> Result<DdsRecorder, String> {
        let mut node = ctx
            .new_node(
                ros2_client::NodeName::new("/", "kilobots_recorder").map_err(|e| format!("{e:?}"))?,
                ros2_client::NodeOptions::new().enable_rosout(false),
            )
            .map_err(|e| format!("{e:?}"))?;
        let mut subs = Vec::new();
        for (topic, ty) in topics {
            subs.push((topic.clone(), ty.clone(), cdr_subscription(&mut node, topic, ty)?));
        }
        let bag = crate::bag::Bag::create(bag_dir, config_yaml, topics.len()).map_err(|e| e.to_string())?;
        Ok(DdsRecorder { _node: node, subs, bag, tick_s, clock_ns: 0, traffic: None })
    }

    /// Writes everything that has arrived; returns how many messages.
    pub fn drain(&mut self) -> Result<usize, String> {
        let mut n = 0;
        for (topic, ty, sub) in &self.subs {
            let always = topic.starts_with("/ga/") || topic == "/kilobots/arena" || topic == "/kilobots/diagnostics";
            while let Some((data, time)) = sub.take_cdr(self.tick_s)? {
                if ty == "rosgraph_msgs/msg/Clock" {
                    self.clock_ns = time.unwrap_or(self.clock_ns);
                }
                if !always && self.traffic.as_ref().is_some_and(|t| !t.load(Ordering::Relaxed)) {
                    continue;
                }
                self.bag.write_cdr(topic, ty, time.unwrap_or(self.clock_ns), &data).map_err(|e| e.to_string())?;
                n += 1;
            }
        }
        Ok(n)
    }

    /// Writes the summary and metadata.yaml.
    pub fn finish(mut self) -> Result<(), String> {
        self.drain()?;
        self.bag.finish().map_err(|e| e.to_string())
    }
}
