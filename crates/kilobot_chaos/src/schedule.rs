//! The schedule of faults: drawn from a seed alone, so that a schedule that
//! failed is replayed by giving its seed again. Times are seconds since the
//! harness started its first round.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// The simulator workers of a chaos run (`sim_0` .. `sim_2`).
pub const WORKERS: usize = 3;

/// The first fault comes this long after the first round starts (the graph has met by then).
const FIRST_FAULT_S: f64 = 10.0;

/// Between the starts of two faults: uniform in this range.
const GAP_S: (f64, f64) = (4.0, 16.0);

/// At most this many faults are in force at once.
const AT_ONCE: usize = 2;

/// A process of the graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Process {
    /// Worker k's `kilobot_sim_node`.
    Sim(usize),
    /// Worker k's `kilobot_controller_node` (all its robots).
    Controllers(usize),
    /// `ga_node`.
    Ga,
}

/// A network namespace of the graph ("host"): a worker's or the GA's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Host {
    Worker(usize),
    Ga,
}

/// One fault, with how long it holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// SIGKILL; the process is started again `restart_after` s later (the GA with `--resume`).
    Kill { process: Process, restart_after: f64 },
    /// SIGSTOP, then SIGCONT `secs` later: a frozen process, not a dead one.
    Freeze { process: Process, secs: f64 },
    /// The host's link down for `secs`.
    Partition { host: Host, secs: f64 },
    /// `percent` of the packets on the host's link dropped, each way, for `secs`.
    Loss { host: Host, percent: u32, secs: f64 },
    /// The host's link held to a slow, queueing rate for `secs`.
    Slow { host: Host, secs: f64 },
    /// A hostile peer sends malformed samples on worker k's robot topics for `secs`.
    Malformed { worker: usize, secs: f64 },
    /// A hostile peer publishes well-formed motor commands for a robot of worker k for `secs`.
    SecondPublisher { worker: usize, secs: f64 },
    /// The output folder's file system full for `secs`.
    DiskFull { secs: f64 },
}

/// What a fault holds while it is in force; two faults on one resource do not overlap.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Resource {
    Process(Process),
    Link(Host),
    Peer(usize),
    Disk,
}

impl Fault {
    /// How long it holds, in seconds.
    pub fn secs(&self) -> f64 {
        match *self {
            Fault::Kill { restart_after, .. } => restart_after,
            Fault::Freeze { secs, .. }
            | Fault::Partition { secs, .. }
            | Fault::Loss { secs, .. }
            | Fault::Slow { secs, .. }
            | Fault::Malformed { secs, .. }
            | Fault::SecondPublisher { secs, .. }
            | Fault::DiskFull { secs } => secs,
        }
    }

    pub fn resource(&self) -> Resource {
        match *self {
            Fault::Kill { process, .. } | Fault::Freeze { process, .. } => Resource::Process(process),
            Fault::Partition { host, .. } | Fault::Loss { host, .. } | Fault::Slow { host, .. } => Resource::Link(host),
            Fault::Malformed { worker, .. } | Fault::SecondPublisher { worker, .. } => Resource::Peer(worker),
            Fault::DiskFull { .. } => Resource::Disk,
        }
    }

    /// The kind, as the report groups faults.
    pub fn kind(&self) -> &'static str {
        match self {
            Fault::Kill { process: Process::Ga, .. } => "kill ga_node",
            Fault::Kill { process: Process::Sim(_), .. } => "kill simulator",
            Fault::Kill { process: Process::Controllers(_), .. } => "kill controllers",
            Fault::Freeze { process: Process::Ga, .. } => "freeze ga_node",
            Fault::Freeze { .. } => "freeze worker node",
            Fault::Partition { .. } => "link down",
            Fault::Loss { .. } => "packet loss",
            Fault::Slow { .. } => "slow link",
            Fault::Malformed { .. } => "malformed samples",
            Fault::SecondPublisher { .. } => "second publisher",
            Fault::DiskFull { .. } => "full disk",
        }
    }

    /// The worker it strikes, if it strikes one.
    pub fn worker(&self) -> Option<usize> {
        match self.resource() {
            Resource::Process(Process::Sim(k) | Process::Controllers(k)) => Some(k),
            Resource::Link(Host::Worker(k)) | Resource::Peer(k) => Some(k),
            _ => None,
        }
    }
}

impl std::fmt::Display for Process {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Process::Sim(k) => write!(f, "sim_{k}'s kilobot_sim_node"),
            Process::Controllers(k) => write!(f, "sim_{k}'s kilobot_controller_node"),
            Process::Ga => write!(f, "ga_node"),
        }
    }
}

impl std::fmt::Display for Host {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Host::Worker(k) => write!(f, "host of sim_{k}"),
            Host::Ga => write!(f, "host of ga_node"),
        }
    }
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Fault::Kill { process: Process::Ga, restart_after } => {
                write!(f, "SIGKILL ga_node, resumed with --resume {restart_after:.1} s later")
            }
            Fault::Kill { process, restart_after } => {
                write!(f, "SIGKILL {process}, restarted {restart_after:.1} s later")
            }
            Fault::Freeze { process, secs } => write!(f, "SIGSTOP {process}, SIGCONT {secs:.1} s later"),
            Fault::Partition { host, secs } => write!(f, "link of the {host} down for {secs:.1} s"),
            Fault::Loss { host, percent, secs } => {
                write!(f, "{percent}% packet loss on the {host}'s link for {secs:.1} s")
            }
            Fault::Slow { host, secs } => write!(f, "the {host}'s link slowed to {SLOW_RATE} for {secs:.1} s"),
            Fault::Malformed { worker, secs } => {
                write!(f, "malformed samples on sim_{worker}'s robot topics for {secs:.1} s")
            }
            Fault::SecondPublisher { worker, secs } => {
                write!(f, "a second publisher of /sim_{worker}/kilobot_1/motor_cmd for {secs:.1} s")
            }
            Fault::DiskFull { secs } => write!(f, "the output folder's disk full for {secs:.1} s"),
        }
    }
}

/// The rate of a slowed link (`tc ... tbf rate`), with its queue.
pub const SLOW_RATE: &str = "128kbit";

/// A fault and when it starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planned {
    pub at: f64,
    pub fault: Fault,
}

/// The schedule of `seed` over `minutes`: a fault every 4-16 s from the
/// 10th second on, at most two in force at once, each drawn with its
/// target and duration (a freeze 1-30 s, a link down
/// 5-60 s, a restart 1-10 s after a kill).
pub fn schedule(seed: u64, minutes: f64) -> Vec<Planned> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let end = minutes * 60.0;
    let mut plan: Vec<Planned> = Vec::new();
    let mut at = FIRST_FAULT_S;
    while at < end {
        let fault = draw(&mut rng);
        // Never more than AT_ONCE in force: wait for the earliest to end.
        let mut ends: Vec<f64> = plan.iter().map(|p| p.at + p.fault.secs()).filter(|&e| e > at).collect::<Vec<_>>();
        ends.sort_by(f64::total_cmp);
        if ends.len() >= AT_ONCE {
            at = ends[ends.len() - AT_ONCE] + 1.0;
        }
        // Nor two on one resource.
        if let Some(busy) = plan
            .iter()
            .filter(|p| p.fault.resource() == fault.resource())
            .map(|p| p.at + p.fault.secs())
            .reduce(f64::max)
        {
            at = at.max(busy + 1.0);
        }
        if at >= end {
            break;
        }
        plan.push(Planned { at: (at * 10.0).round() / 10.0, fault });
        at += rng.random_range(GAP_S.0..GAP_S.1);
    }
    plan
}

fn draw(rng: &mut Pcg64) -> Fault {
    let secs = |rng: &mut Pcg64, lo: f64, hi: f64| (rng.random_range(lo..hi) * 10.0_f64).round() / 10.0;
    let worker = |rng: &mut Pcg64| rng.random_range(0..WORKERS);
    let host =
        |rng: &mut Pcg64| if rng.random_bool(0.25) { Host::Ga } else { Host::Worker(rng.random_range(0..WORKERS)) };
    let node = |rng: &mut Pcg64| match rng.random_range(0..2) {
        0 => Process::Sim(rng.random_range(0..WORKERS)),
        _ => Process::Controllers(rng.random_range(0..WORKERS)),
    };
    match rng.random_range(0..14) {
        0 | 1 => Fault::Kill { process: node(rng), restart_after: secs(rng, 1.0, 10.0) },
        2 => Fault::Kill { process: Process::Ga, restart_after: secs(rng, 1.0, 5.0) },
        3 | 4 => Fault::Freeze { process: node(rng), secs: secs(rng, 1.0, 30.0) },
        5 => Fault::Freeze { process: Process::Ga, secs: secs(rng, 1.0, 30.0) },
        6 | 7 => Fault::Partition { host: host(rng), secs: secs(rng, 5.0, 60.0) },
        8 => Fault::Loss { host: host(rng), percent: rng.random_range(5..=30), secs: secs(rng, 5.0, 60.0) },
        9 => Fault::Slow { host: host(rng), secs: secs(rng, 5.0, 60.0) },
        10 | 11 => Fault::Malformed { worker: worker(rng), secs: secs(rng, 2.0, 20.0) },
        12 => Fault::SecondPublisher { worker: worker(rng), secs: secs(rng, 2.0, 20.0) },
        _ => Fault::DiskFull { secs: secs(rng, 3.0, 30.0) },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_one_schedule_and_another_seed_another() {
        assert_eq!(schedule(5, 10.0), schedule(5, 10.0));
        assert_ne!(schedule(5, 10.0), schedule(6, 10.0));
    }

    #[test]
    fn at_most_two_faults_hold_at_once_and_none_share_a_resource() {
        for seed in 0..50 {
            let plan = schedule(seed, 20.0);
            assert!(plan.len() > 20, "seed {seed}: only {} faults in 20 minutes", plan.len());
            for p in &plan {
                let holding: Vec<_> = plan.iter().filter(|q| q.at <= p.at && q.at + q.fault.secs() > p.at).collect();
                assert!(holding.len() <= AT_ONCE, "seed {seed}: {} faults at {} s", holding.len(), p.at);
                let same = holding.iter().filter(|q| q.fault.resource() == p.fault.resource()).count();
                assert_eq!(same, 1, "seed {seed}: two faults on {:?} at {} s", p.fault.resource(), p.at);
            }
        }
    }

    #[test]
    fn every_kind_of_fault_comes_up_within_the_issues_ranges() {
        let plan: Vec<Fault> = (0..20).flat_map(|s| schedule(s, 20.0)).map(|p| p.fault).collect();
        for kind in [
            "kill ga_node",
            "kill simulator",
            "kill controllers",
            "freeze ga_node",
            "freeze worker node",
            "link down",
            "packet loss",
            "slow link",
            "malformed samples",
            "second publisher",
            "full disk",
        ] {
            assert!(plan.iter().any(|f| f.kind() == kind), "no {kind} in 20 schedules");
        }
        for f in &plan {
            let (lo, hi) = match f {
                Fault::Kill { process: Process::Ga, .. } => (1.0, 5.0),
                Fault::Kill { .. } => (1.0, 10.0),
                Fault::Freeze { .. } => (1.0, 30.0),
                Fault::Partition { .. } | Fault::Loss { .. } | Fault::Slow { .. } => (5.0, 60.0),
                Fault::Malformed { .. } | Fault::SecondPublisher { .. } => (2.0, 20.0),
                Fault::DiskFull { .. } => (3.0, 30.0),
            };
            assert!((lo..=hi).contains(&f.secs()), "{f}");
        }
    }
}
