//! `kilobot_chaos`: a real multi-worker run under a seeded schedule of
//! faults, which must end with the embedded run's bytes.
//!
//! Three simulator workers (`kilobot_sim_node` and
//! `kilobot_controller_node` with `--namespace sim_<k>`) and `ga_node
//! --workers` run in network namespaces of their own, joined by a bridge
//! (net.rs); a peer in a fifth watches the workers and turns hostile when
//! told (peer.rs). The GA's output folder is a small tmpfs. While the
//! schedule runs (schedule.rs), the GA runs round after round of one
//! experiment, each round's `generations.csv` and population compared
//! with the embedded run's; the round in progress when the schedule ends
//! finishes undisturbed. Then every process is stopped, none may be left
//! in the namespaces, and the report gives each fault with the time the
//! graph took to name it and to do work again.
//!
//! Needs root (network namespaces, a tmpfs mount in a private mount
//! namespace), `ip` and `tc` (iproute2) and `nft` (nftables).

mod net;
mod nodes;
mod peer;
mod schedule;

use clap::Parser;
use nodes::Node;
use schedule::{Fault, Host, Planned, Process, WORKERS};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Run a multi-worker evolution under a seeded schedule of faults and check it ends with the embedded run's bytes
#[derive(Parser)]
#[command(version)]
struct Args {
    /// Minutes during which faults come (the round in progress then finishes undisturbed)
    #[arg(long, default_value_t = 3.0)]
    minutes: f64,
    /// The schedule's seed (default: drawn and printed); a schedule that failed replays with its seed
    #[arg(long)]
    seed: Option<u64>,
    /// Folder for the embedded run, every node's log and the report (default: a new folder under /tmp)
    #[arg(long)]
    out: Option<PathBuf>,
    /// Folder holding kilobots, ga_node, kilobot_sim_node and kilobot_controller_node (default: this program's)
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// Generations of each round's run
    #[arg(long, default_value_t = 30)]
    generations: u32,
    /// Print the schedule of the seed and exit
    #[arg(long)]
    print_schedule: bool,
}

/// The run every round repeats: clonal evaluation, 10 evaluations a
/// generation of 3000 ticks each (about a second on a worker), so that
/// faults land inside evaluations.
fn experiment(generations: u32) -> Vec<String> {
    format!(
        "exp1a --setting N --trials 1 --generations {generations} --ticks 3000 --robots 10 --evaluation clonal --seed 7"
    )
    .split(' ')
    .map(String::from)
    .collect()
}

/// The results compared: they are the run (the rest is drawn from them).
const COMPARED: [&str; 2] = ["generations.csv", "populations/N_trial00.json"];

/// The size of the GA's output file system.
const DISK: &str = "64m";

/// A recovery slower than this (the rejoin timeout, the longest wait the graph documents) is a finding.
const RECOVERY_BOUND_S: f64 = 90.0;

/// The round in progress when the schedule ends must finish within this.
const FINISH_BOUND_S: f64 = 600.0;

/// The hosts, in the order of net::Net's members.
const HOSTS: [&str; 5] = ["sim_0", "sim_1", "sim_2", "ga", "peer"];
const GA_HOST: usize = 3;
const PEER_HOST: usize = 4;

fn host_index(h: Host) -> usize {
    match h {
        Host::Worker(k) => k,
        Host::Ga => GA_HOST,
    }
}

/// What became of one planned fault.
struct Record {
    planned: Planned,
    /// None until due; then whether it was applied (or why not).
    applied: Option<Result<(), String>>,
    start: f64,
    end: Option<f64>,
    /// What the report adds to the fault's line.
    note: String,
}

impl Record {
    fn holding(&self) -> bool {
        matches!(self.applied, Some(Ok(()))) && self.end.is_none()
    }
}

/// Why ga_node is not running.
#[derive(Clone, Copy, PartialEq, Debug)]
enum GaDown {
    /// Killed by fault `i`: resumed when it ends.
    Killed(usize),
    /// Stopped on the full disk of fault `i`: resumed when the disk has room again.
    Disk(usize),
    /// Exited by itself: resumed at this second.
    Unexpected(f64),
}

struct Chaos {
    clock: Instant,
    net: net::Net,
    peer: peer::Peer,
    /// Per worker: simulator, controllers.
    workers: Vec<(Node, Node)>,
    ga: Node,
    ga_down: Option<GaDown>,
    round: usize,
    rounds: Vec<(usize, Result<(), String>)>,
    disk: PathBuf,
    generations: u32,
    expected: Vec<Vec<u8>>,
    /// (second, round, journal lines) whenever the GA's journal grew.
    progress: Vec<(f64, usize, usize)>,
    findings: Vec<String>,
    records: Vec<Record>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let seed = args.seed.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64 % 1_000_000)
    });
    let plan = schedule::schedule(seed, args.minutes);
    println!(
        "chaos schedule of seed {seed}, {} minutes: {} faults (replay: kilobot_chaos --seed {seed} --minutes {})",
        args.minutes,
        plan.len(),
        args.minutes
    );
    for (i, p) in plan.iter().enumerate() {
        println!("  {i:3}  {:7.1} s  {}", p.at, p.fault);
    }
    if args.print_schedule {
        return ExitCode::SUCCESS;
    }
    match run(&args, seed, plan) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => {
            eprintln!("chaos: FAILED (replay the schedule with --seed {seed} --minutes {})", args.minutes);
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("error: kilobot_chaos: {e}");
            ExitCode::from(2)
        }
    }
}

/// Enters a mount namespace of its own, so that the tmpfs it mounts goes
/// when the harness and its children do, whatever ends them.
fn private_mounts() -> Result<(), String> {
    // SAFETY: plain syscalls on this (still single-threaded) process, with valid C strings.
    unsafe {
        if libc::unshare(libc::CLONE_NEWNS) != 0 {
            return Err(format!("unshare(CLONE_NEWNS): {}", std::io::Error::last_os_error()));
        }
        let root = c"/";
        if libc::mount(
            std::ptr::null(),
            root.as_ptr(),
            std::ptr::null(),
            libc::MS_REC | libc::MS_PRIVATE,
            std::ptr::null(),
        ) != 0
        {
            return Err(format!("making / private: {}", std::io::Error::last_os_error()));
        }
    }
    Ok(())
}

fn mount_tmpfs(at: &Path) -> Result<(), String> {
    let status = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={DISK}"), "tmpfs"])
        .arg(at)
        .status()
        .map_err(|e| format!("mount: {e}"))?;
    if !status.success() {
        return Err(format!("mounting a {DISK} tmpfs on {}", at.display()));
    }
    Ok(())
}

fn run(args: &Args, seed: u64, plan: Vec<Planned>) -> Result<bool, String> {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return Err("needs root: it makes network namespaces (ip netns) and mounts a tmpfs".into());
    }
    private_mounts()?;
    let bins = match &args.bin_dir {
        Some(d) => d.clone(),
        None => std::env::current_exe()
            .map_err(|e| e.to_string())?
            .parent()
            .ok_or("no folder of this program")?
            .to_path_buf(),
    };
    for b in ["kilobots", "ga_node", "kilobot_sim_node", "kilobot_controller_node"] {
        if !bins.join(b).is_file() {
            return Err(format!(
                "{} is missing (build with `cargo build --release --workspace`, or give --bin-dir)",
                bins.join(b).display()
            ));
        }
    }
    let out = match &args.out {
        Some(o) => o.clone(),
        None => std::env::temp_dir().join(format!("kilobot_chaos_{seed}_{}", std::process::id())),
    };
    let logs = out.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| format!("{}: {e}", logs.display()))?;
    println!("chaos: logs, the embedded run and the report in {}", out.display());

    // The embedded run: the bytes every round must give.
    let embedded = out.join("embedded");
    let _ = std::fs::remove_dir_all(&embedded);
    let status = std::process::Command::new(bins.join("kilobots"))
        .arg("evolve")
        .args(experiment(args.generations))
        .args(["-q", "--record", "none", "--out"])
        .arg(&embedded)
        .status()
        .map_err(|e| format!("kilobots evolve: {e}"))?;
    if !status.success() {
        return Err(format!("the embedded run failed ({status})"));
    }
    let expected = COMPARED
        .iter()
        .map(|f| std::fs::read(embedded.join(f)).map_err(|e| format!("{}/{f}: {e}", embedded.display())))
        .collect::<Result<Vec<_>, _>>()?;

    let disk = out.join("disk");
    std::fs::create_dir_all(&disk).map_err(|e| format!("{}: {e}", disk.display()))?;
    mount_tmpfs(&disk)?;
    let net = net::Net::new(&format!("kbc{}", std::process::id()), &HOSTS)?;
    let clock = Instant::now();
    let peer = peer::Peer::start(net.path(PEER_HOST), net.members[PEER_HOST].addr, WORKERS, clock);
    let mut workers = Vec::new();
    for k in 0..WORKERS {
        let lan = ["--lan-address".to_string(), net.members[k].addr.to_string()];
        let ns = ["--namespace".to_string(), format!("sim_{k}")];
        let sim_args = [experiment(args.generations), ns.to_vec(), lan.to_vec(), vec!["-q".into()]].concat();
        let ctl_args: Vec<String> =
            "exp1a --setting N --robot-count 10".split(' ').map(String::from).chain(ns).chain(lan).collect();
        let mut sim = Node::new(
            &format!("sim_{k}.sim"),
            net.path(k),
            bins.join("kilobot_sim_node"),
            sim_args,
            logs.join(format!("sim_{k}.sim.log")),
            clock,
        );
        let mut ctl = Node::new(
            &format!("sim_{k}.controllers"),
            net.path(k),
            bins.join("kilobot_controller_node"),
            ctl_args,
            logs.join(format!("sim_{k}.controllers.log")),
            clock,
        );
        // One after another, as launch_scripts/evolve.sh starts them (ARCHITECTURE.md, "Decisions": starting participants).
        sim.start()?;
        std::thread::sleep(Duration::from_millis(300));
        ctl.start()?;
        std::thread::sleep(Duration::from_millis(300));
        workers.push((sim, ctl));
    }
    let ga = Node::new("ga_node", net.path(GA_HOST), bins.join("ga_node"), Vec::new(), logs.join("ga_node.log"), clock);
    let records = plan
        .into_iter()
        .map(|planned| Record { planned, applied: None, start: 0.0, end: None, note: String::new() })
        .collect();
    let mut chaos = Chaos {
        clock,
        net,
        peer,
        workers,
        ga,
        ga_down: None,
        round: 0,
        rounds: Vec::new(),
        disk,
        generations: args.generations,
        expected,
        progress: Vec::new(),
        findings: Vec::new(),
        records,
    };
    chaos.start_round()?;
    let end = args.minutes * 60.0;
    loop {
        let t = chaos.now();
        chaos.step(t, end)?;
        if chaos.ga_down.is_none() && !chaos.ga.running() {
            break;
        }
        if t > end + FINISH_BOUND_S {
            chaos
                .findings
                .push(format!("the last round did not finish within {FINISH_BOUND_S} s of the schedule's end"));
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Ok(chaos.finish(&out))
}

impl Chaos {
    fn now(&self) -> f64 {
        self.clock.elapsed().as_secs_f64()
    }

    fn round_dir(&self) -> PathBuf {
        self.disk.join(format!("round_{}", self.round))
    }

    fn ga_common(&self) -> Vec<String> {
        ["--workers", "--lan-address", &self.net.members[GA_HOST].addr.to_string(), "--record", "none"]
            .map(String::from)
            .to_vec()
    }

    fn start_round(&mut self) -> Result<(), String> {
        self.round += 1;
        let out = self.round_dir().display().to_string();
        let a = [experiment(self.generations), self.ga_common(), vec!["--out".into(), out]].concat();
        self.ga.start_with(Some(a))?;
        self.ga_down = None;
        Ok(())
    }

    fn resume(&mut self) -> Result<(), String> {
        let a = [vec!["--resume".into(), self.round_dir().display().to_string()], self.ga_common()].concat();
        self.ga.start_with(Some(a))?;
        self.ga_down = None;
        Ok(())
    }

    fn node(&mut self, p: Process) -> &mut Node {
        match p {
            Process::Sim(k) => &mut self.workers[k].0,
            Process::Controllers(k) => &mut self.workers[k].1,
            Process::Ga => &mut self.ga,
        }
    }

    /// One look at everything: faults due start or end, the GA's state, nodes that died by themselves.
    fn step(&mut self, t: f64, end: f64) -> Result<(), String> {
        for i in 0..self.records.len() {
            let r = &self.records[i];
            if r.applied.is_none() && r.planned.at <= t {
                let applied = self.apply(i, t);
                if let Err(why) = &applied {
                    println!("chaos: {t:7.1} s  fault {i} skipped: {why}");
                }
                let r = &mut self.records[i];
                r.applied = Some(applied);
                r.start = t;
            } else if r.holding() && r.start + r.planned.fault.secs() <= t {
                self.records[i].end = Some(t);
                if let Err(e) = self.revert(i) {
                    self.findings.push(format!("ending fault {i} ({}): {e}", self.records[i].planned.fault));
                }
            }
        }
        self.watch_ga(t, end)?;
        for k in 0..WORKERS {
            for p in [Process::Sim(k), Process::Controllers(k)] {
                let struck = self
                    .records
                    .iter()
                    .any(|r| r.holding() && matches!(r.planned.fault, Fault::Kill { process, .. } if process == p));
                if struck {
                    continue;
                }
                let node = self.node(p);
                if let Some(status) = node.exited() {
                    let what =
                        format!("{t:.1} s: {} exited by itself ({status}); see {}", node.name, node.log().display());
                    node.start()?;
                    println!("chaos: {what}; restarted");
                    self.findings.push(what);
                }
            }
        }
        self.peer.check().map_err(|e| format!("the hostile peer: {e}"))?;
        self.note_progress(t);
        Ok(())
    }

    fn apply(&mut self, i: usize, t: f64) -> Result<(), String> {
        let fault = self.records[i].planned.fault;
        println!("chaos: {t:7.1} s  fault {i}: {fault}");
        match fault {
            Fault::Kill { process, .. } | Fault::Freeze { process, .. } if !self.node(process).running() => {
                Err(format!("{process} was not running"))
            }
            Fault::Kill { process, .. } => {
                self.node(process).kill();
                if process == Process::Ga {
                    self.ga_down = Some(GaDown::Killed(i));
                    // Their evaluations finish for nobody; the resumed GA must count each once.
                    let busy = self.peer.busy.lock().map(|b| b.clone()).unwrap_or_default();
                    let busy: Vec<String> = busy.into_iter().filter(|b| b.1).map(|b| b.0).collect();
                    self.records[i].note = format!(
                        " ({} mid-evaluation)",
                        if busy.is_empty() { "no worker".into() } else { busy.join(", ") }
                    );
                }
                Ok(())
            }
            Fault::Freeze { process, .. } => {
                self.node(process).signal(libc::SIGSTOP);
                Ok(())
            }
            Fault::Partition { host, .. } => self.net.link(host_index(host), false),
            Fault::Loss { host, percent, .. } => self.net.loss(host_index(host), Some(percent)),
            Fault::Slow { host, .. } => self.net.slow(host_index(host), true),
            Fault::Malformed { worker, .. } => {
                self.peer.set(worker, |h| h.malformed = true);
                Ok(())
            }
            Fault::SecondPublisher { worker, .. } => {
                self.peer.set(worker, |h| h.second_publisher = true);
                Ok(())
            }
            Fault::DiskFull { .. } => fill(&self.disk.join("filler")),
        }
    }

    fn revert(&mut self, i: usize) -> Result<(), String> {
        let fault = self.records[i].planned.fault;
        match fault {
            Fault::Kill { process: Process::Ga, .. } => match self.ga_down {
                Some(GaDown::Killed(j)) if j == i => self.resume(),
                _ => Ok(()),
            },
            Fault::Kill { process, .. } => self.node(process).start(),
            Fault::Freeze { process, .. } => {
                self.node(process).signal(libc::SIGCONT);
                Ok(())
            }
            Fault::Partition { host, .. } => self.net.link(host_index(host), true),
            Fault::Loss { host, .. } => self.net.loss(host_index(host), None),
            Fault::Slow { host, .. } => self.net.slow(host_index(host), false),
            Fault::Malformed { worker, .. } => {
                self.peer.set(worker, |h| h.malformed = false);
                Ok(())
            }
            Fault::SecondPublisher { worker, .. } => {
                self.peer.set(worker, |h| h.second_publisher = false);
                Ok(())
            }
            Fault::DiskFull { .. } => {
                std::fs::remove_file(self.disk.join("filler")).map_err(|e| format!("removing the filler: {e}"))?;
                match self.ga_down {
                    Some(GaDown::Disk(j)) if j == i => self.resume(),
                    _ => Ok(()),
                }
            }
        }
    }

    /// A round that ended is compared and the next begun (while the schedule runs); a GA that stopped is resumed when it may be.
    fn watch_ga(&mut self, t: f64, end: f64) -> Result<(), String> {
        if let Some(GaDown::Unexpected(at)) = self.ga_down
            && t >= at
        {
            return self.resume();
        }
        let Some(status) = self.ga.exited() else { return Ok(()) };
        if status.success() {
            let verdict = self.compare();
            println!(
                "chaos: {t:7.1} s  round {} finished: {}",
                self.round,
                match &verdict {
                    Ok(()) => "the embedded bytes".to_string(),
                    Err(e) => format!("DIFFERS: {e}"),
                }
            );
            self.rounds.push((self.round, verdict));
            if t < end {
                self.start_round()?;
            }
            return Ok(());
        }
        let full = self.records.iter().position(|r| r.holding() && matches!(r.planned.fault, Fault::DiskFull { .. }));
        let said_full =
            |ga: &Node, from: f64| ga.lines_since(from).iter().any(|(_, l)| l.contains("No space left on device"));
        match full {
            Some(i) if said_full(&self.ga, self.records[i].start) => {
                println!("chaos: {t:7.1} s  ga_node stopped on the full disk ({status}); resumed when it has room");
                self.ga_down = Some(GaDown::Disk(i));
            }
            _ => {
                let last: Vec<String> = self.ga.lines_since(t - 30.0).into_iter().map(|l| l.1).rev().take(5).collect();
                self.findings.push(format!(
                    "{t:.1} s: ga_node exited ({status}) with no fault to explain it: {}",
                    last.join(" | ")
                ));
                println!("chaos: {t:7.1} s  ga_node exited unexpectedly ({status}); resumed in 1 s");
                self.ga_down = Some(GaDown::Unexpected(t + 1.0));
            }
        }
        Ok(())
    }

    fn compare(&self) -> Result<(), String> {
        let dir = self.round_dir();
        for (f, want) in COMPARED.iter().zip(&self.expected) {
            let got = std::fs::read(dir.join(f)).map_err(|e| format!("{}/{f}: {e}", dir.display()))?;
            if &got != want {
                return Err(format!("{}/{f} is not the embedded run's", dir.display()));
            }
        }
        Ok(())
    }

    fn note_progress(&mut self, t: f64) {
        let journal = self.round_dir().join("checkpoints/N_trial00.log");
        let lines = std::fs::read(&journal).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
        if self.progress.last().is_none_or(|&(_, r, l)| (r, l) != (self.round, lines)) && lines > 0 {
            self.progress.push((t, self.round, lines));
        }
    }

    /// The first second after `after` at which the GA's journal grew.
    fn ga_worked_after(&self, after: f64) -> Option<f64> {
        self.progress.iter().find(|p| p.0 > after).map(|p| p.0)
    }

    /// What fault `i` cost: when the graph named it (a warning of the GA
    /// naming the struck worker, any worker for the GA's own link, the
    /// simulator's count of malformed samples, the GA's exit on the full
    /// disk), looked for until 15 s after it ended; and when the struck part
    /// worked again after it ended (the worker answered an evaluation, or
    /// the GA wrote a generation), unless another fault struck that part
    /// first (then the recovery is that fault's).
    fn outcome(&self, i: usize) -> (Option<f64>, Recovery) {
        let r = &self.records[i];
        let Some(end) = r.end.filter(|_| matches!(r.applied, Some(Ok(())))) else { return (None, Recovery::Never) };
        let window = |t: f64| t >= r.start && t <= end + 15.0;
        let named = |node: &Node, needle: &str| {
            node.lines_since(r.start)
                .into_iter()
                .find(|(t, l)| window(*t) && l.starts_with("warning") && l.contains(needle))
                .map(|l| l.0 - r.start)
        };
        let detect = match r.planned.fault {
            Fault::DiskFull { .. } => self
                .ga
                .lines_since(r.start)
                .into_iter()
                .find(|(t, l)| window(*t) && l.contains("No space left"))
                .map(|l| l.0 - r.start),
            Fault::Kill { process: Process::Ga, .. } | Fault::Freeze { process: Process::Ga, .. } => None,
            Fault::Malformed { worker, .. } => named(&self.workers[worker].0, "(malformed sample)"),
            f => match f.worker() {
                Some(k) => named(&self.ga, &format!("worker /sim_{k}")),
                None => named(&self.ga, "worker /sim_"),
            },
        };
        // The part struck: a worker, or (None) the run as a whole.
        let part = r.planned.fault.worker();
        let worked = match part {
            Some(k) => self.peer.worked_after(&format!("/sim_{k}"), end),
            None => self.ga_worked_after(end),
        };
        let next = self.records.iter().enumerate().skip(i + 1).find(|(_, q)| {
            matches!(q.applied, Some(Ok(()))) && q.planned.fault.worker() == part && worked.is_none_or(|w| q.start < w)
        });
        let recovery = match (next, worked) {
            (Some((j, _)), _) => Recovery::Superseded(j),
            (None, Some(w)) => Recovery::After(w - end),
            (None, None) => Recovery::Never,
        };
        (detect, recovery)
    }

    /// Stops everything, checks nothing is left, prints and writes the report; whether the chaos passed.
    fn finish(mut self, out: &Path) -> bool {
        let t = self.now();
        for i in 0..self.records.len() {
            if self.records[i].holding() {
                self.records[i].end = Some(t);
                let _ = self.revert(i);
            }
        }
        let grace = Duration::from_secs(5);
        if self.ga.running() && !self.ga.stop(grace) {
            self.findings.push(format!("ga_node did not end on SIGTERM within {grace:?}"));
        }
        for (sim, ctl) in &mut self.workers {
            for n in [sim, ctl] {
                if n.running() && !n.stop(grace) {
                    self.findings.push(format!("{} did not end on SIGTERM within {grace:?}", n.name));
                }
            }
        }
        let slow: Vec<String> = (0..self.records.len())
            .filter_map(|i| match self.outcome(i).1 {
                Recovery::After(took) if took > RECOVERY_BOUND_S => Some(format!(
                    "recovery from fault {i} ({}) took {took:.1} s, more than {RECOVERY_BOUND_S} s",
                    self.records[i].planned.fault
                )),
                _ => None,
            })
            .collect();
        self.findings.extend(slow);
        let left = self.left_behind();
        if !left.is_empty() {
            self.findings.push(format!("processes left in the run's namespaces: {}", left.join(", ")));
        }
        let report = self.report();
        print!("{report}");
        let path = out.join("report.txt");
        if let Err(e) = std::fs::write(&path, &report) {
            eprintln!("warning: kilobot_chaos: {}: {e}", path.display());
        }
        self.findings.is_empty() && !self.rounds.is_empty() && self.rounds.iter().all(|r| r.1.is_ok())
    }

    /// Every process still inside one of the run's network namespaces.
    fn left_behind(&self) -> Vec<String> {
        let ours: Vec<String> = (0..HOSTS.len()).filter_map(|i| self.net.identity(i)).collect();
        let me = std::process::id().to_string();
        let mut left = Vec::new();
        for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
            let pid = e.file_name().to_string_lossy().to_string();
            if !pid.chars().all(|c| c.is_ascii_digit()) || pid == me {
                continue;
            }
            let Ok(ns) = std::fs::read_link(e.path().join("ns/net")) else { continue };
            if ours.contains(&ns.to_string_lossy().to_string()) {
                let comm = std::fs::read_to_string(e.path().join("comm")).unwrap_or_default();
                left.push(format!("{pid} ({})", comm.trim()));
            }
        }
        left
    }

    fn report(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let secs = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
        let _ = writeln!(s, "\nchaos report: {} faults planned, {} rounds", self.records.len(), self.rounds.len());
        let _ = writeln!(s, "  {:>3}  {:>7}  {:<72}  {:>9}  {:>10}", "#", "at s", "fault", "detect s", "recover s");
        let mut by_kind: std::collections::BTreeMap<&str, (usize, Vec<f64>, Vec<f64>)> = Default::default();
        for (i, r) in self.records.iter().enumerate() {
            let text = match &r.applied {
                None => continue,
                Some(Err(why)) => format!("{} (skipped: {why})", r.planned.fault),
                Some(Ok(())) => format!("{}{}", r.planned.fault, r.note),
            };
            let (detect, recovery) = self.outcome(i);
            let (recover, shown) = match recovery {
                Recovery::After(v) => (Some(v), format!("{v:.1}")),
                Recovery::Superseded(j) => (None, format!("see {j}")),
                Recovery::Never => (None, "-".to_string()),
            };
            let _ = writeln!(s, "  {i:3}  {:7.1}  {text:<72}  {:>9}  {shown:>10}", r.start, secs(detect));
            if matches!(r.applied, Some(Ok(()))) {
                let k = by_kind.entry(r.planned.fault.kind()).or_default();
                k.0 += 1;
                k.1.extend(detect);
                k.2.extend(recover);
            }
        }
        let _ = writeln!(
            s,
            "\n  {:<20} {:>7} {:>10} {:>10} {:>11} {:>11}",
            "kind", "applied", "detect p50", "detect max", "recover p50", "recover max"
        );
        for (kind, (n, d, r)) in &by_kind {
            let _ = writeln!(
                s,
                "  {kind:<20} {n:>7} {:>10} {:>10} {:>11} {:>11}",
                secs(median(d)),
                secs(max(d)),
                secs(median(r)),
                secs(max(r))
            );
        }
        let sent = self.peer.sent.lock().map(|s| s.clone()).unwrap_or_default();
        let _ = writeln!(
            s,
            "\n  hostile samples sent: {} malformed, {} commands of a second publisher",
            sent.iter().map(|s| s.0).sum::<u64>(),
            sent.iter().map(|s| s.1).sum::<u64>()
        );
        let stall = self.progress.windows(2).map(|w| (w[1].0 - w[0].0, w[0].0)).max_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((gap, from)) = stall {
            let _ = writeln!(s, "  longest the run went without writing a generation: {gap:.1} s (from {from:.1} s)");
        }
        for (round, verdict) in &self.rounds {
            let _ = writeln!(
                s,
                "  round {round}: {}",
                match verdict {
                    Ok(()) => "generations.csv and population identical to the embedded run's".to_string(),
                    Err(e) => format!("DIFFERS: {e}"),
                }
            );
        }
        for f in &self.findings {
            let _ = writeln!(s, "  finding: {f}");
        }
        let ok = self.findings.is_empty() && !self.rounds.is_empty() && self.rounds.iter().all(|r| r.1.is_ok());
        let _ = writeln!(
            s,
            "chaos: {}",
            if ok { "passed: every round gave the embedded bytes, nothing left running" } else { "FAILED" }
        );
        s
    }
}

/// When a struck part worked again after its fault.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Recovery {
    /// This many seconds after the fault ended.
    After(f64),
    /// Another fault (this one) struck the part before it worked again.
    Superseded(usize),
    /// Not before the run ended.
    Never,
}

fn median(v: &[f64]) -> Option<f64> {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied()
}

fn max(v: &[f64]) -> Option<f64> {
    v.iter().copied().reduce(f64::max)
}

/// Fills the file system of `path` with one file of zeros, to the last byte it takes.
fn fill(path: &Path) -> Result<(), String> {
    use std::io::Write;
    let mut f = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let block = vec![0u8; 1 << 16];
    loop {
        match f.write(&block) {
            Ok(0) => return Ok(()),
            Ok(_) => {}
            Err(e) if e.raw_os_error() == Some(libc::ENOSPC) => return Ok(()),
            Err(e) => return Err(format!("{}: {e}", path.display())),
        }
    }
}
