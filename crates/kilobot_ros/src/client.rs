//! The GA's side of the graph: load LUTs with `set_lut`, run an evaluation
//! with `evaluate`. Requests sent before a server has matched are lost
//! (volatile DDS), so every call is repeated until it is answered; both
//! services are idempotent (the simulator answers a repeated evaluate from
//! its cache instead of running it again).
//!
//! Every wait has a bound that fits what is awaited ([`Patience`]): the
//! first contact with a graph that may still be starting, a running
//! simulator (which publishes a heartbeat every second: silence means it stopped),
//! and a peer that fell silent coming back.

use crate::endpoint;
use crate::qos;
use crate::rmw::{Client, Context, Node, Publisher, Subscription, Waiter};
use crate::{Result, RosError, ctx};
use kilobot_evolve::Cancel;
use kilobot_msgs as wire;
use kilobot_msgs::topics::{self, Delivery, Namespace, Topic};
use kilobot_sim::{EvaluationMetrics, EvaluationOutcome, EvaluationSeed};
use ros2_client::Message;
use rustdds::mio1::Token;
use std::time::{Duration, Instant};

/// How long the GA waits, and for what.
#[derive(Clone, Copy, Debug)]
pub struct Patience {
    /// For the first answer of a node (the graph may still be starting): 60 s.
    pub first_contact: Duration,
    /// A running simulator that publishes no heartbeat (one a second) for
    /// this long is named silent: 5 s.
    pub silence: Duration,
    /// A node that fell silent has this long to answer again before the run
    /// ends with its name (a restarted peer needs DDS to forget the dead
    /// one first, up to its lease: 10 s for our nodes, `net::LEASE`): 90 s.
    pub rejoin: Duration,
}

impl Default for Patience {
    fn default() -> Self {
        Patience {
            first_contact: Duration::from_secs(60),
            silence: Duration::from_secs(5),
            rejoin: Duration::from_secs(90),
        }
    }
}

/// Clients of every robot's `set_lut` and of the simulator's `evaluate`.
pub struct GraphClient {
    _node: Node,
    set_lut: Vec<(usize, Client<wire::SetLutRequest, wire::SetLutResponse>)>,
    evaluate: Client<wire::EvaluateRequest, wire::EvaluateResponse>,
    reset: Client<wire::ResetRequest, wire::ResetResponse>,
    heartbeat: Subscription<wire::Diagnostics>,
    /// Wakes the wait for an evaluation on its answer or a heartbeat.
    waiter: Waiter,
    pub patience: Patience,
    /// Whether each node has answered once (then waits are no longer first contact).
    luts_answered: bool,
    sim_answered: bool,
    /// The id of the last evaluate call: random start (no two clients, nor
    /// a restarted one, share ids), one more per call.
    calls: u64,
    context: Context,
    /// For each robot left to an external controller, the `set_lut`
    /// service a LUT controller would serve ([`GraphClient::leave_external`]).
    external: Vec<(usize, String)>,
    /// Raised by a stop signal: every wait then ends with [`RosError::Stopped`].
    stop: Cancel,
}

fn call<Req: Message + Clone + 'static, Resp: Message + 'static>(
    client: &Client<Req, Resp>,
    req: Req,
    resend: Duration,
    timeout: Duration,
    what: &str,
) -> Result<Resp> {
    let start = Instant::now();
    let mut ids = Vec::new();
    let mut last_send = None::<Instant>;
    loop {
        if last_send.is_none_or(|t| t.elapsed() >= resend) {
            // A request that cannot go out now (a full window) goes out at the next resend.
            if let Ok(id) = client.send_request(req.clone()) {
                ids.push(id);
            }
            last_send = Some(Instant::now());
        }
        // An answer that does not decode is not ours to wait for: skip it.
        while let Ok(Some((id, resp))) = client.receive_response() {
            if ids.contains(&id) {
                return Ok(resp);
            }
        }
        if start.elapsed() > timeout {
            return Err(RosError::Protocol(format!("{what}: no answer within {timeout:?}; is the node running?")));
        }
        std::thread::sleep(Duration::from_micros(200));
    }
}

impl GraphClient {
    /// Clients for the `set_lut` of `lut_robots` and for `/kilobots/evaluate`.
    pub fn new(context: impl Into<Context>, lut_robots: &[usize]) -> Result<GraphClient> {
        GraphClient::new_in(context, &Namespace::default(), lut_robots)
    }

    /// The same for the worker in namespace `ns` (`<ns>/kilobot_<i>/set_lut`, `<ns>/kilobots/evaluate`).
    pub fn new_in(context: impl Into<Context>, ns: &Namespace, lut_robots: &[usize]) -> Result<GraphClient> {
        let context: Context = context.into();
        let mut node = context.node(&endpoint::node_namespace(ns, "/"), "kilobot_ga", false)?;
        let qos = qos::of(Delivery::Lockstep);
        let mut set_lut = Vec::new();
        for &i in lut_robots {
            let robot_ns = ns.resolve(&topics::robot_namespace(i));
            set_lut.push((i, node.client::<wire::SetLut>(&robot_ns, topics::SET_LUT, &qos)?));
        }
        let sim = ns.resolve(topics::SIMULATOR_NAMESPACE);
        let mut evaluate = node.client::<wire::Evaluate>(&sim, topics::EVALUATE, &qos)?;
        let reset = node.client::<wire::Reset>(&sim, topics::RESET, &qos)?;
        let mut heartbeat = node.subscription(&Topic::Heartbeat.name_in(ns), &qos::of(Topic::Heartbeat.delivery()))?;
        let mut waiter = Waiter::new(8)?;
        waiter.register(&mut evaluate, Token(0))?;
        waiter.register(&mut heartbeat, Token(1))?;
        Ok(GraphClient {
            _node: node,
            set_lut,
            evaluate,
            reset,
            heartbeat,
            waiter,
            patience: Patience::default(),
            luts_answered: false,
            sim_answered: false,
            calls: {
                use std::hash::{BuildHasher, Hasher};
                std::collections::hash_map::RandomState::new().build_hasher().finish() >> 1
            },
            context,
            external: Vec::new(),
            stop: Cancel::new(),
        })
    }

    /// Ends every wait of this client with [`RosError::Stopped`] once
    /// `cancel` is raised (the first stop signal), so that a run stops in
    /// the middle of an evaluation instead of after its repeats and timeouts.
    pub fn stop_on(&mut self, cancel: &Cancel) {
        self.stop = cancel.clone();
    }

    /// Declares `robots` (in this client's namespace) driven by external
    /// controllers: from now on every [`GraphClient::set_luts`] fails,
    /// naming them, while DDS discovery shows a LUT controller serving one
    /// of their `set_lut` (a `kilobot_controller_node` started for them too,
    /// which would wait for a LUT the GA never loads, and hold the robots
    /// from an external controller: the run would only time out).
    pub fn leave_external(&mut self, ns: &Namespace, robots: &[usize]) {
        self.external = robots
            .iter()
            .map(|&i| (i, format!("{}/{}", ns.resolve(&topics::robot_namespace(i)), topics::SET_LUT)))
            .collect();
    }

    /// The external robots that a LUT controller serves now, by discovery.
    fn external_yet_served(&self) -> Vec<usize> {
        if self.external.is_empty() {
            return Vec::new();
        }
        let graph = self.context.readers();
        self.external.iter().filter(|(_, service)| graph.serves(service)).map(|(i, _)| *i).collect()
    }

    /// Loads each `(robot, genes)` into that robot's controller: every
    /// request out at once, then the answers collected (one round trip for
    /// the whole swarm). `rejoining`: the controllers fell silent and get
    /// [`Patience::rejoin`] to answer again.
    pub fn set_luts(&mut self, luts: &[(usize, &[f64])], rejoining: bool) -> Result<()> {
        let timeout = match (rejoining, self.luts_answered) {
            (true, _) => self.patience.rejoin,
            (false, true) => self.patience.silence,
            (false, false) => self.patience.first_contact,
        };
        let mut pending = Vec::with_capacity(luts.len());
        for &(robot, genes) in luts {
            let client = self
                .set_lut
                .iter()
                .position(|(i, _)| *i == robot)
                .ok_or_else(|| RosError::Protocol(format!("robot {robot} has no LUT controller in this graph")))?;
            pending.push((robot, client, wire::SetLutRequest { genes: genes.to_vec() }, Vec::new()));
        }
        let start = Instant::now();
        let resend = Duration::from_millis(500);
        let mut last_send: Option<Instant> = None;
        while !pending.is_empty() {
            if last_send.is_none_or(|t| t.elapsed() >= resend) {
                for (_, c, req, ids) in &mut pending {
                    if let Ok(id) = self.set_lut[*c].1.send_request(req.clone()) {
                        ids.push(id);
                    }
                }
                last_send = Some(Instant::now());
            }
            let mut refused = None;
            pending.retain(|(robot, c, _, ids)| {
                while let Ok(Some((id, resp))) = self.set_lut[*c].1.receive_response() {
                    if ids.contains(&id) {
                        if !resp.success {
                            refused = Some(format!("set_lut of robot {robot}: refused: {}", resp.message));
                        }
                        return false;
                    }
                }
                true
            });
            if let Some(why) = refused {
                return Err(RosError::Protocol(why));
            }
            if pending.is_empty() {
                break;
            }
            if self.stop.is_cancelled() {
                return Err(RosError::Stopped);
            }
            if start.elapsed() > timeout {
                return Err(RosError::Unanswered { robots: pending.iter().map(|p| p.0).collect(), timeout });
            }
            std::thread::sleep(Duration::from_micros(100));
        }
        self.luts_answered = true;
        let served = self.external_yet_served();
        if !served.is_empty() {
            let robots = crate::args::robot_ranges(&served);
            return Err(RosError::Protocol(format!(
                "robots {robots} are external (--external-robots), yet a LUT controller serves their set_lut, waiting for LUTs the GA never loads, and no other controller may drive them beside it: start kilobot_controller_node without them (--except {robots}), or leave them out of --external-robots"
            )));
        }
        Ok(())
    }

    /// The robots whose LUT this client sets.
    pub fn lut_robots(&self) -> Vec<usize> {
        self.set_lut.iter().map(|(i, _)| *i).collect()
    }

    /// Places the robots anew; `scenario` (YAML, may be empty) replaces the lights.
    pub fn reset(&self, trial_seed: u64, evaluation_index: u64, scenario: &str) -> Result<()> {
        let req = wire::ResetRequest { trial_seed, evaluation_index, scenario: scenario.to_string() };
        let resp = call(&self.reset, req, Duration::from_millis(500), self.patience.first_contact, "reset")?;
        if resp.success { Ok(()) } else { Err(RosError::Protocol(format!("reset refused: {}", resp.message))) }
    }

    /// Runs one evaluation on the simulator, which checks that it runs the
    /// configuration `fingerprint` names (empty: no check). The answer may
    /// be a failure (see [`wire::EvaluateResponse::silent_robots`]); an
    /// error means no simulator answered: none came at first contact, or a
    /// running one stopped its heartbeat and did not come back.
    pub fn evaluate(
        &mut self,
        trial_seed: u64,
        evaluation_index: u64,
        fingerprint: &str,
    ) -> Result<wire::EvaluateResponse> {
        self.calls += 1;
        let req = wire::EvaluateRequest {
            trial_seed,
            evaluation_index,
            fingerprint: fingerprint.to_string(),
            call_id: self.calls,
        };
        let resend = Duration::from_secs(3);
        let mut ids = Vec::new();
        let mut last_send: Option<Instant> = None;
        let mut last_life = Instant::now();
        let mut last_tick: Option<u64> = None;
        let mut warned = false;
        loop {
            if self.stop.is_cancelled() {
                return Err(RosError::Stopped);
            }
            if last_send.is_none_or(|t| t.elapsed() >= resend) {
                if let Ok(id) = self.evaluate.send_request(req.clone()) {
                    ids.push(id);
                }
                last_send = Some(Instant::now());
            }
            while let Ok(Some((id, resp))) = self.evaluate.receive_response() {
                if ids.contains(&id) {
                    self.sim_answered = true;
                    if warned {
                        eprintln!("kilobot_ga: the simulator answers again");
                    }
                    return Ok(resp);
                }
            }
            let mut dropped = 0;
            while let Some((h, _)) = endpoint::take_valid(&self.heartbeat, &mut dropped) {
                last_tick = Some(h.tick);
                last_life = Instant::now();
                if warned {
                    eprintln!("kilobot_ga: the simulator runs again");
                    warned = false;
                }
            }
            let quiet = last_life.elapsed();
            let since = || match last_tick {
                Some(tick) => format!("since tick {tick}"),
                None => "since the request".to_string(),
            };
            if !self.sim_answered && last_tick.is_none() {
                if quiet > self.patience.first_contact {
                    return Err(RosError::Protocol(format!(
                        "evaluate: no simulator answered /kilobots/evaluate within {:?}; is kilobot_sim_node running?",
                        self.patience.first_contact
                    )));
                }
            } else if quiet > self.patience.rejoin {
                return Err(RosError::Protocol(format!(
                    "evaluate: the simulator has been silent {} (no heartbeat for {} s); is kilobot_sim_node running?",
                    since(),
                    quiet.as_secs()
                )));
            } else if quiet > self.patience.silence && !warned {
                eprintln!(
                    "warning: kilobot_ga: the simulator has been silent {} (no heartbeat for {} s); waiting up to {:?} for it to come back",
                    since(),
                    quiet.as_secs(),
                    self.patience.rejoin
                );
                warned = true;
            }
            // Woken by an answer or a heartbeat: an evaluation takes seconds,
            // and a busy wait here would take CPU from the lockstep.
            self.waiter.wait(Duration::from_millis(100))?;
        }
    }
}

impl GraphClient {
    /// One evaluation: each `(robot, genes)` loaded with [`GraphClient::set_luts`]
    /// (`rejoining` as there), then [`GraphClient::evaluate`].
    pub fn load_and_evaluate(
        &mut self,
        luts: &[(usize, &[f64])],
        rejoining: bool,
        seed: EvaluationSeed,
        fingerprint: &str,
    ) -> Result<wire::EvaluateResponse> {
        match self.set_luts(luts, rejoining) {
            // Controllers that served earlier LUTs and fell silent before this
            // evaluation: the same as falling silent during it (the caller
            // waits for them to come back, up to the rejoin timeout).
            Err(RosError::Unanswered { robots, timeout }) if !rejoining && self.luts_answered => {
                let silent_robots = robots.iter().map(|&i| i as u32).collect();
                return Ok(wire::EvaluateResponse {
                    success: false,
                    silent_robots,
                    message: RosError::Unanswered { robots, timeout }.to_string(),
                    ..Default::default()
                });
            }
            r => r?,
        }
        self.evaluate(seed.trial_seed, seed.index, fingerprint)
    }
}

/// The outcome a successful evaluate answer carries.
pub fn outcome_of(r: &wire::EvaluateResponse) -> EvaluationOutcome {
    EvaluationOutcome {
        fitness: r.fitness.clone(),
        metrics: EvaluationMetrics {
            mean_light_distance_m: r.mean_light_distance_m,
            phototaxis_fraction: r.phototaxis_fraction,
            clusters: r.clusters as usize,
            largest_cluster_fraction: r.largest_cluster_fraction,
        },
    }
}

/// The GA's statistics topic, /ga/generation.
pub struct StatsPublisher {
    _node: Node,
    publisher: Publisher<wire::GenerationStats>,
    population: Publisher<wire::Population>,
}

impl StatsPublisher {
    pub fn new(context: impl Into<Context>) -> Result<StatsPublisher> {
        let mut node = context.into().node("/", "kilobot_ga_stats", false)?;
        let publisher = node.publisher(&Topic::Generation.name(), &qos::of(Topic::Generation.delivery()))?;
        let population = node.publisher(&Topic::Population.name(), &qos::of(Topic::Population.delivery()))?;
        Ok(StatsPublisher { _node: node, publisher, population })
    }

    /// Publishes one generation's statistics.
    pub fn publish(&self, stats: wire::GenerationStats) -> Result<()> {
        self.publisher.publish(stats).map_err(ctx("publishing /ga/generation"))
    }

    /// Publishes one generation's LUTs and fitness on /ga/population.
    pub fn publish_population(&self, population: wire::Population) -> Result<()> {
        self.population.publish(population).map_err(ctx("publishing /ga/population"))
    }
}
