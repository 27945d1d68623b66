//! Evaluations spread over simulator workers through DDS itself: every
//! `kilobot_sim_node` announces its namespace and configuration fingerprint
//! on `/kilobots/workers` once a second; a [`Dispatcher`] hears them, gives
//! each worker whose fingerprint is the run's own a thread with a
//! [`GraphClient`] in its namespace, and hands out evaluations from one
//! queue to whichever worker is free. Workers that join late get work the
//! moment they announce themselves; one that fails an evaluation (it died,
//! went silent past [`Patience::silence`], or lost its controllers) gives
//! it back to the queue for another worker and sits out a while before it
//! is tried again. A worker with another fingerprint is refused by name.
//!
//! Each evaluation is fully given by its seed and its LUTs, and
//! [`Dispatcher::evaluate_all`] returns outcomes in the order it was given
//! them, so results do not depend on which worker ran what, or on how many
//! there were.

use crate::client::{GraphClient, Patience, outcome_of};
use crate::endpoint;
use crate::qos;
use crate::rmw::{Context, Node, Subscription};
use kilobot_evolve::EvolveError;
use kilobot_ga::Genome;
use kilobot_msgs as wire;
use kilobot_msgs::topics::{Namespace, Topic};
use kilobot_sim::{EvaluationOutcome, EvaluationSeed};
use std::collections::{BTreeMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often one evaluation may fail on a worker before the run gives up on it.
pub const MAX_ATTEMPTS: u32 = 5;

/// A worker not heard for this long takes no new work (it is gone or cut off).
const ANNOUNCE_STALE: Duration = Duration::from_secs(3);

/// How long a worker that failed an evaluation sits out, doubled on each further failure (at most 16x).
const BENCH: Duration = Duration::from_secs(5);

/// How often a dispatcher that is not quiet prints its state.
const REPORT_EVERY: Duration = Duration::from_secs(10);

/// One evaluation waiting for a worker.
struct Task {
    swarm: Vec<Genome>,
    seed: EvaluationSeed,
    attempts: u32,
    reply: mpsc::Sender<Result<EvaluationOutcome, String>>,
}

/// A worker that has a thread.
struct Live {
    last_seen: Instant,
    done: u64,
}

#[derive(Default)]
struct State {
    queue: VecDeque<Task>,
    live: BTreeMap<Namespace, Live>,
    /// Workers that failed: until when they sit out, and how often they failed.
    benched: BTreeMap<Namespace, (Instant, u32)>,
    /// Workers refused for another fingerprint, with theirs.
    refused: BTreeMap<Namespace, String>,
    in_flight: usize,
    done: u64,
    /// Evaluations each worker finished, gone ones included.
    done_by: BTreeMap<Namespace, u64>,
    /// Workers admitted so far, gone ones included.
    joined: usize,
    /// Since when there has been work but no live worker.
    stranded_since: Option<Instant>,
    /// Whether any worker ever finished an evaluation (then waits are for a rejoin, not a first contact).
    any_done: bool,
    /// Why the run is over (one of its trials failed): what every further request is answered.
    aborted: Option<String>,
}

struct Shared {
    state: Mutex<State>,
    wake: Condvar,
    stop: AtomicBool,
}

impl Shared {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        // A worker thread that panicked leaves the state as consistent as
        // any other step does: keep going with it.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// What every worker is asked to run with.
#[derive(Clone, Debug)]
pub struct DispatchOptions {
    /// The configuration fingerprint of the run; workers with another are refused.
    pub fingerprint: String,
    /// The robots whose LUT the GA loads (all but the external ones).
    pub lut_robots: Vec<usize>,
    /// The robots left to external controllers (`--external-robots`).
    pub external: Vec<usize>,
    pub patience: Patience,
    /// No status lines (warnings still go to stderr).
    pub quiet: bool,
    /// The first evaluations wait until this many workers have joined (at
    /// most [`Patience::first_contact`]), so that a run does not start on
    /// the first worker heard while the others are a moment behind.
    pub min_workers: usize,
}

/// Hands out evaluations to the simulator workers it discovers (see the module docs).
pub struct Dispatcher {
    shared: Arc<Shared>,
    discovery: Option<JoinHandle<()>>,
    min_workers: usize,
    first_contact: Duration,
    started: Instant,
}

/// A snapshot of the dispatcher, for progress lines.
struct DispatchStatus {
    /// Live workers and the evaluations each finished.
    workers: Vec<(Namespace, u64)>,
    queued: usize,
    in_flight: usize,
    done: u64,
}

impl Dispatcher {
    /// Starts listening on `/kilobots/workers` on `ctx`.
    pub fn start(ctx: impl Into<Context>, opts: DispatchOptions) -> crate::Result<Dispatcher> {
        let ctx: Context = ctx.into();
        let shared = Arc::new(Shared { state: Mutex::default(), wake: Condvar::new(), stop: AtomicBool::new(false) });
        let mut node = ctx.node("/", "kilobot_ga_dispatch", false)?;
        let announcements =
            node.subscription::<wire::Worker>(&Topic::Workers.name(), &qos::of(Topic::Workers.delivery()))?;
        let (min_workers, first_contact) = (opts.min_workers, opts.patience.first_contact);
        let (s, c) = (shared.clone(), ctx);
        let discovery = std::thread::spawn(move || discover(&s, &c, node, announcements, &opts));
        Ok(Dispatcher { shared, discovery: Some(discovery), min_workers, first_contact, started: Instant::now() })
    }

    /// Runs every (swarm, seed) on some worker, side by side as far as
    /// there are workers; the outcomes come back in the order given. Once
    /// `cancel` is raised (a stop signal) it stops waiting and gives
    /// [`EvolveError::Cancelled`]: the generation is abandoned.
    pub fn evaluate_all(
        &self,
        work: Vec<(Vec<Genome>, EvaluationSeed)>,
        cancel: &kilobot_evolve::Cancel,
    ) -> Result<Vec<EvaluationOutcome>, EvolveError> {
        let mut answers = Vec::with_capacity(work.len());
        {
            let mut st = self.shared.lock();
            while st.joined < self.min_workers && self.started.elapsed() < self.first_contact && st.aborted.is_none() {
                st = self.shared.wake.wait_timeout(st, Duration::from_millis(100)).unwrap_or_else(|p| p.into_inner()).0;
            }
            if let Some(why) = &st.aborted {
                return Err(EvolveError::Transport(why.clone().into()));
            }
            for (swarm, seed) in work {
                let (reply, answer) = mpsc::channel();
                st.queue.push_back(Task { swarm, seed, attempts: 0, reply });
                answers.push(answer);
            }
        }
        self.shared.wake.notify_all();
        let mut outcomes = Vec::with_capacity(answers.len());
        for a in answers {
            loop {
                match a.recv_timeout(Duration::from_millis(100)) {
                    Ok(Ok(outcome)) => break outcomes.push(outcome),
                    Ok(Err(why)) => return Err(EvolveError::Transport(why.into())),
                    Err(mpsc::RecvTimeoutError::Timeout) if cancel.is_cancelled() => {
                        return Err(EvolveError::Cancelled);
                    }
                    Err(mpsc::RecvTimeoutError::Timeout) => {}
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        return Err(EvolveError::Transport("the dispatcher stopped".into()));
                    }
                }
            }
        }
        Ok(outcomes)
    }

    /// Ends the run: the evaluations waiting for a worker, and every later
    /// request, are answered with `why` (one trial failed; the others need not
    /// run on). Evaluations already running finish.
    pub fn abort(&self, why: &str) {
        let mut st = self.shared.lock();
        st.aborted.get_or_insert_with(|| why.to_string());
        for t in st.queue.drain(..) {
            let _ = t.reply.send(Err(why.to_string()));
        }
    }

    /// The evaluations each worker finished so far, those gone included.
    pub fn done_by_worker(&self) -> Vec<(Namespace, u64)> {
        self.shared.lock().done_by.iter().map(|(n, d)| (n.clone(), *d)).collect()
    }
}

impl Drop for Dispatcher {
    /// Stops discovery and the workers' threads (a worker in the middle of
    /// an evaluation finishes it first; nobody waits for it).
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        self.shared.wake.notify_all();
        if let Some(t) = self.discovery.take() {
            let _ = t.join();
        }
    }
}

fn status(st: &State) -> DispatchStatus {
    DispatchStatus {
        workers: st.live.iter().map(|(ns, l)| (ns.clone(), l.done)).collect(),
        queued: st.queue.len(),
        in_flight: st.in_flight,
        done: st.done,
    }
}

impl std::fmt::Display for DispatchStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<String> = self.workers.iter().map(|(ns, done)| format!("{ns} {done}")).collect();
        write!(
            f,
            "{} workers ({}), {} evaluations in flight, {} queued, {} done",
            self.workers.len(),
            names.join(", "),
            self.in_flight,
            self.queued,
            self.done
        )
    }
}

/// The discovery thread: admits announced workers, fails the queue when no
/// worker has come for too long, prints the state now and then.
fn discover(
    shared: &Arc<Shared>,
    ctx: &Context,
    _node: Node,
    announcements: Subscription<wire::Worker>,
    opts: &DispatchOptions,
) {
    let started = Instant::now();
    let mut reported = (Instant::now(), 0u64);
    let mut dropped = 0;
    while !shared.stop.load(Ordering::Relaxed) {
        while let Some((w, _)) = endpoint::take_valid(&announcements, &mut dropped) {
            let Ok(ns) = Namespace::parse(&w.namespace) else { continue };
            admit(shared, ctx, ns, &w, opts);
        }
        let mut st = shared.lock();
        if st.queue.is_empty() || !st.live.is_empty() {
            st.stranded_since = None;
        } else {
            let since = *st.stranded_since.get_or_insert(Instant::now());
            let (waited, bound, what) = match st.any_done {
                false => (started.elapsed(), opts.patience.first_contact, "came"),
                true => (since.elapsed(), opts.patience.rejoin, "is left"),
            };
            if waited > bound {
                let refused: Vec<String> = st.refused.keys().map(|n| n.to_string()).collect();
                let why = format!(
                    "no simulator worker {what} within {bound:?} (heard on {}: {}); start kilobot_sim_node and kilobot_controller_node with the run's experiment, setting and flags",
                    kilobot_msgs::topics::WORKERS,
                    if refused.is_empty() { "none".to_string() } else { format!("refused {}", refused.join(", ")) }
                );
                for t in st.queue.drain(..) {
                    let _ = t.reply.send(Err(why.clone()));
                }
            }
        }
        if !opts.quiet && reported.0.elapsed() >= REPORT_EVERY && st.done + st.queue.len() as u64 > 0 {
            let rate = (st.done - reported.1) as f64 / reported.0.elapsed().as_secs_f64();
            eprintln!("kilobot_ga: {}, {rate:.2} evaluations/s", status(&st));
            reported = (Instant::now(), st.done);
        }
        drop(st);
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A worker announced itself: note it alive, or give it a thread, or refuse it.
fn admit(shared: &Arc<Shared>, ctx: &Context, ns: Namespace, w: &wire::Worker, opts: &DispatchOptions) {
    let mut st = shared.lock();
    if w.fingerprint != opts.fingerprint {
        if st.refused.insert(ns.clone(), w.fingerprint.clone()).as_ref() != Some(&w.fingerprint) {
            eprintln!(
                "warning: kilobot_ga: refused worker {ns}: it simulates configuration {} but this run is {} (start it with the same experiment, setting and flags)",
                w.fingerprint, opts.fingerprint
            );
        }
        return;
    }
    st.refused.remove(&ns);
    if let Some(l) = st.live.get_mut(&ns) {
        l.last_seen = Instant::now();
        return;
    }
    if st.benched.get(&ns).is_some_and(|(until, _)| Instant::now() < *until) {
        return;
    }
    st.live.insert(ns.clone(), Live { last_seen: Instant::now(), done: 0 });
    st.joined += 1;
    shared.wake.notify_all();
    if !opts.quiet {
        eprintln!("kilobot_ga: worker {ns} joined ({} robots)", w.robots);
    }
    let (s, c, o) = (shared.clone(), ctx.clone(), opts.clone());
    std::thread::spawn(move || work(&s, &c, &ns, &o));
}

/// A worker's thread: takes evaluations from the queue and runs them on
/// its simulator until it fails one or stops announcing itself.
fn work(shared: &Arc<Shared>, ctx: &Context, ns: &Namespace, opts: &DispatchOptions) {
    let leave = |why: Option<String>| {
        let mut st = shared.lock();
        st.live.remove(ns);
        if let Some(why) = why {
            let failures = st.benched.get(ns).map_or(0, |b| b.1) + 1;
            let pause = BENCH * 2u32.pow((failures - 1).min(4));
            st.benched.insert(ns.clone(), (Instant::now() + pause, failures));
            eprintln!("warning: kilobot_ga: worker {ns}: {why}; it sits out {pause:?}");
        }
        drop(st);
        shared.wake.notify_all();
    };
    let mut client = match GraphClient::new_in(ctx, ns, &opts.lut_robots) {
        Ok(c) => c,
        Err(e) => return leave(Some(e.to_string())),
    };
    client.leave_external(ns, &opts.external);
    // A worker that falls silent gives its evaluation back soon: others can run it.
    client.patience = Patience { rejoin: opts.patience.silence * 2, ..opts.patience };
    loop {
        let mut task = {
            let mut st = shared.lock();
            loop {
                if shared.stop.load(Ordering::Relaxed) {
                    drop(st);
                    return leave(None);
                }
                if st.live.get(ns).is_none_or(|l| l.last_seen.elapsed() > ANNOUNCE_STALE) {
                    drop(st);
                    return leave(None);
                }
                if let Some(t) = st.queue.pop_front() {
                    st.in_flight += 1;
                    break t;
                }
                st = shared.wake.wait_timeout(st, Duration::from_millis(200)).unwrap_or_else(|p| p.into_inner()).0;
            }
        };
        let result = run_on(&mut client, &opts.lut_robots, &task, &opts.fingerprint);
        let mut st = shared.lock();
        st.in_flight -= 1;
        match result {
            Ok(outcome) => {
                st.done += 1;
                st.any_done = true;
                st.benched.remove(ns);
                if let Some(l) = st.live.get_mut(ns) {
                    l.done += 1;
                }
                *st.done_by.entry(ns.clone()).or_default() += 1;
                let _ = task.reply.send(Ok(outcome));
            }
            Err(why) => {
                task.attempts += 1;
                let what = format!("evaluation {} of trial seed {}: {why}", task.seed.index, task.seed.trial_seed);
                if task.attempts >= MAX_ATTEMPTS {
                    let _ =
                        task.reply.send(Err(format!("{what} (failed {MAX_ATTEMPTS} times, the last on worker {ns})")));
                } else {
                    st.queue.push_front(task);
                }
                drop(st);
                return leave(Some(format!("{what}; it goes to another worker")));
            }
        }
    }
}

/// One evaluation on one worker: its LUTs loaded, then evaluate.
fn run_on(
    client: &mut GraphClient,
    robots: &[usize],
    task: &Task,
    fingerprint: &str,
) -> Result<EvaluationOutcome, String> {
    let luts: Vec<(usize, &[f64])> = robots.iter().map(|&i| (i, &task.swarm[i][..])).collect();
    let r = client.load_and_evaluate(&luts, false, task.seed, fingerprint).map_err(|e| e.to_string())?;
    if !r.success {
        return Err(r.message);
    }
    Ok(outcome_of(&r))
}
