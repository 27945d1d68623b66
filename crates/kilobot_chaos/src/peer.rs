//! The peer of its own host: it watches `/kilobots/workers` (each worker's
//! count of answered evaluations, which tells when a struck worker does
//! work again) and, when the schedule says, turns hostile: 1-byte samples
//! under our type names on a worker's robot topics, or well-formed motor
//! commands for a robot that already has a driver.

use kilobot_msgs as wire;
use kilobot_msgs::topics::{Namespace, RobotTopic, Topic};
use kilobot_ros::{endpoint, net, qos};
use std::collections::BTreeMap;
use std::net::Ipv4Addr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A sample of someone else's layout, 1 byte long, sent under our type names.
#[derive(serde::Serialize, serde::Deserialize, Debug, Clone)]
struct Garbage {
    byte: u8,
}
impl ros2_client::Message for Garbage {}

/// What the hostile side does to one worker now.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Hostility {
    pub malformed: bool,
    pub second_publisher: bool,
}

/// Per worker namespace, the seconds at which its evaluation count changed, with the count.
pub type Seen = Arc<Mutex<BTreeMap<String, Vec<(f64, u64)>>>>;

/// Per worker namespace, whether its last announcement said it was running an evaluation.
pub type Busy = Arc<Mutex<BTreeMap<String, bool>>>;

pub struct Peer {
    pub seen: Seen,
    pub busy: Busy,
    hostility: Arc<Mutex<Vec<Hostility>>>,
    /// Samples sent per worker: malformed, second-publisher commands.
    pub sent: Arc<Mutex<Vec<(u64, u64)>>>,
    quit: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<Result<(), String>>>,
}

impl Peer {
    /// Starts the peer in the namespace of `netns`, talking only on `addr`.
    pub fn start(netns: PathBuf, addr: Ipv4Addr, workers: usize, clock: Instant) -> Peer {
        let seen = Seen::default();
        let hostility = Arc::new(Mutex::new(vec![Hostility::default(); workers]));
        let sent = Arc::new(Mutex::new(vec![(0, 0); workers]));
        let quit = Arc::new(AtomicBool::new(false));
        let busy = Busy::default();
        let (s, b, h, n, q) = (seen.clone(), busy.clone(), hostility.clone(), sent.clone(), quit.clone());
        let thread = std::thread::spawn(move || run(&netns, addr, workers, clock, (&s, &b), &h, &n, &q));
        Peer { seen, busy, hostility, sent, quit, thread: Some(thread) }
    }

    pub fn set(&self, worker: usize, f: impl FnOnce(&mut Hostility)) {
        f(&mut self.hostility.lock().unwrap_or_else(|p| p.into_inner())[worker]);
    }

    /// Whether the peer still runs (else why it stopped).
    pub fn check(&mut self) -> Result<(), String> {
        if self.thread.as_ref().is_some_and(|t| t.is_finished()) {
            let t = self.thread.take().expect("checked");
            return t.join().unwrap_or_else(|_| Err("the peer thread panicked".into()));
        }
        Ok(())
    }

    /// The first second after `after` at which worker `ns` had answered more evaluations than just before it.
    pub fn worked_after(&self, ns: &str, after: f64) -> Option<f64> {
        let seen = self.seen.lock().unwrap_or_else(|p| p.into_inner());
        let counts = seen.get(ns)?;
        let before = counts.iter().rev().find(|(t, _)| *t <= after).map(|c| c.1);
        counts.iter().find(|(t, n)| *t > after && before.is_none_or(|b| *n != b) && *n > 0).map(|c| c.0)
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        self.quit.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run(
    netns: &std::path::Path,
    addr: Ipv4Addr,
    workers: usize,
    clock: Instant,
    (seen, busy): (&Seen, &Busy),
    hostility: &Mutex<Vec<Hostility>>,
    sent: &Mutex<Vec<(u64, u64)>>,
    quit: &AtomicBool,
) -> Result<(), String> {
    let ns = std::fs::File::open(netns).map_err(|e| format!("{}: {e}", netns.display()))?;
    // SAFETY: setns(2) with CLONE_NEWNET moves only this thread (and the threads it starts) into the namespace.
    if unsafe { libc::setns(std::os::fd::AsRawFd::as_raw_fd(&ns), libc::CLONE_NEWNET) } != 0 {
        return Err(format!("setns into {}: {}", netns.display(), std::io::Error::last_os_error()));
    }
    let ctx = net::context_on(net::Reach::Address(addr), 0).map_err(|e| format!("the peer's DDS participant: {e}"))?;
    let e = |what: &str| {
        let what = what.to_string();
        move |e: kilobot_ros::RosError| format!("the peer's {what}: {e}")
    };
    let mut node = endpoint::node(&ctx, "/", "kilobot_chaos_peer").map_err(e("node"))?;
    let t = endpoint::topic(&mut node, Topic::Workers, &qos::of(Topic::Workers.delivery())).map_err(e("topic"))?;
    let announcements =
        node.create_subscription::<wire::Worker>(&t, None).map_err(|x| format!("the peer's subscription: {x}"))?;
    let lockstep = qos::of(Topic::Robot(0, RobotTopic::MotorCmd).delivery());
    let mut garbage = Vec::new();
    let mut commands = Vec::new();
    for k in 0..workers {
        let ns = Namespace::parse(&format!("/sim_{k}")).map_err(|x| format!("namespace: {x}"))?;
        let mut on = |topic: Topic| endpoint::topic_in(&mut node, &ns, topic, &lockstep).map_err(e("topic"));
        let (cmd, light) = (on(Topic::Robot(0, RobotTopic::MotorCmd))?, on(Topic::Robot(0, RobotTopic::Light))?);
        let second = on(Topic::Robot(1, RobotTopic::MotorCmd))?;
        let bad = |x: ros2_client::CreateError| format!("the peer's publisher of malformed samples: {x}");
        let a = node.create_publisher::<Garbage>(&cmd, None).map_err(bad)?;
        let b = node.create_publisher::<Garbage>(&light, None).map_err(bad)?;
        garbage.push((a, b));
        commands.push(
            node.create_publisher::<wire::MotorCommand>(&second, None)
                .map_err(|x| format!("the peer's command publisher: {x}"))?,
        );
    }
    let mut dropped = 0;
    let mut tick = 0u64;
    while !quit.load(Ordering::Relaxed) {
        while let Some((w, _)) = endpoint::take_valid(&announcements, &mut dropped) {
            busy.lock().unwrap_or_else(|p| p.into_inner()).insert(w.namespace.clone(), w.busy);
            let mut seen = seen.lock().unwrap_or_else(|p| p.into_inner());
            let counts = seen.entry(w.namespace.clone()).or_default();
            if counts.last().is_none_or(|c| c.1 != w.evaluations) {
                counts.push((clock.elapsed().as_secs_f64(), w.evaluations));
            }
        }
        let now: Vec<Hostility> = hostility.lock().unwrap_or_else(|p| p.into_inner()).clone();
        for (k, h) in now.iter().enumerate() {
            let mut sent = sent.lock().unwrap_or_else(|p| p.into_inner());
            if h.malformed {
                let _ = garbage[k].0.publish(Garbage { byte: 0xff });
                let _ = garbage[k].1.publish(Garbage { byte: 0xff });
                sent[k].0 += 2;
            }
            if h.second_publisher {
                // Well formed, for ticks near any evaluation's: a driver that is not the robot's controller.
                tick = tick.wrapping_add(1);
                let _ = commands[k].publish(wire::MotorCommand { tick: tick % 4000, left: 1.0, right: 0.0 });
                sent[k].1 += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(())
}
