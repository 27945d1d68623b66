//! The GA's side of the graph: load LUTs with `set_lut`, run an evaluation
//! with `evaluate`. Requests sent before a server has matched are lost
//! (volatile DDS), so every call is repeated until it is answered; both
//! services are idempotent (the simulator answers a repeated evaluate from
//! its cache instead of running it again).

use crate::endpoint;
use crate::qos;
use crate::{Result, RosError, ctx};
use kilobot_msgs as wire;
use kilobot_msgs::topics::{self, Delivery, Topic};
use ros2_client::{Client, Context, Message, Node};
use std::time::{Duration, Instant};

/// Clients of every robot's `set_lut` and of the simulator's `evaluate`.
pub struct GraphClient {
    _node: Node,
    set_lut: Vec<(usize, Client<wire::SetLutRequest, wire::SetLutResponse>)>,
    evaluate: Client<wire::EvaluateRequest, wire::EvaluateResponse>,
    reset: Client<wire::ResetRequest, wire::ResetResponse>,
    /// How long to wait for any answer before giving up (evaluations are long).
    pub call_timeout: Duration,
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
            ids.push(client.send_request(req.clone()).map_err(ctx(what))?);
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
    pub fn new(context: &Context, lut_robots: &[usize]) -> Result<GraphClient> {
        let mut node = endpoint::node(context, "/", "kilobot_ga")?;
        let qos = qos::of(Delivery::Lockstep);
        let mut set_lut = Vec::new();
        for &i in lut_robots {
            let ns = topics::robot_namespace(i);
            set_lut.push((i, endpoint::client::<wire::SetLut>(&mut node, &ns, topics::SET_LUT, &qos)?));
        }
        let sim = topics::SIMULATOR_NAMESPACE;
        let evaluate = endpoint::client::<wire::Evaluate>(&mut node, sim, topics::EVALUATE, &qos)?;
        let reset = endpoint::client::<wire::Reset>(&mut node, sim, topics::RESET, &qos)?;
        Ok(GraphClient { _node: node, set_lut, evaluate, reset, call_timeout: Duration::from_secs(600) })
    }

    /// Loads `genes` into robot `robot`'s controller.
    pub fn set_lut(&self, robot: usize, genes: &[f64]) -> Result<()> {
        let (_, client) = self
            .set_lut
            .iter()
            .find(|(i, _)| *i == robot)
            .ok_or_else(|| RosError::Protocol(format!("robot {robot} has no LUT controller in this graph")))?;
        let what = format!("set_lut of robot {robot}");
        let resp = call(
            client,
            wire::SetLutRequest { genes: genes.to_vec() },
            Duration::from_millis(500),
            Duration::from_secs(60),
            &what,
        )?;
        if resp.success { Ok(()) } else { Err(RosError::Protocol(format!("{what}: refused: {}", resp.message))) }
    }

    /// The robots whose LUT this client sets.
    pub fn lut_robots(&self) -> Vec<usize> {
        self.set_lut.iter().map(|(i, _)| *i).collect()
    }

    /// Places the robots anew; `scenario` (YAML, may be empty) replaces the lights.
    pub fn reset(&self, trial_seed: u64, evaluation_index: u64, scenario: &str) -> Result<()> {
        let req = wire::ResetRequest { trial_seed, evaluation_index, scenario: scenario.to_string() };
        let resp = call(&self.reset, req, Duration::from_millis(500), Duration::from_secs(60), "reset")?;
        if resp.success { Ok(()) } else { Err(RosError::Protocol(format!("reset refused: {}", resp.message))) }
    }

    /// Runs one evaluation on the simulator, which checks that it runs the
    /// configuration `fingerprint` names (empty: no check).
    pub fn evaluate(
        &self,
        trial_seed: u64,
        evaluation_index: u64,
        fingerprint: &str,
    ) -> Result<wire::EvaluateResponse> {
        let req = wire::EvaluateRequest { trial_seed, evaluation_index, fingerprint: fingerprint.to_string() };
        let resp = call(&self.evaluate, req, Duration::from_secs(3), self.call_timeout, "evaluate")?;
        if resp.success { Ok(resp) } else { Err(RosError::Protocol(format!("evaluate failed: {}", resp.message))) }
    }
}

/// The GA's statistics topic, /ga/generation.
pub struct StatsPublisher {
    _node: Node,
    publisher: ros2_client::Publisher<wire::GenerationStats>,
    population: ros2_client::Publisher<wire::Population>,
}

impl StatsPublisher {
    pub fn new(context: &Context) -> Result<StatsPublisher> {
        let mut node = endpoint::node(context, "/", "kilobot_ga_stats")?;
        let t = endpoint::topic(&mut node, Topic::Generation, &qos::of(Topic::Generation.delivery()))?;
        let publisher = node.create_publisher(&t, None).map_err(ctx("generation publisher"))?;
        let t = endpoint::topic(&mut node, Topic::Population, &qos::of(Topic::Population.delivery()))?;
        let population = node.create_publisher(&t, None).map_err(ctx("population publisher"))?;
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
