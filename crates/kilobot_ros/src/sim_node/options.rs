//! The simulator node's options, and the parameters `ros2 param` shows.

use super::*;

/// How the simulator waits for the controllers.
#[derive(Clone, Debug)]
pub struct SimNodeOptions {
    /// After this long without a robot's command for the current tick the
    /// evaluation ends, naming the silent robots (2 s).
    pub tick_timeout: Duration,
    /// At the first tick of an evaluation the readings are re-sent every
    /// `handshake_resend` until every robot has answered (100 ms) ...
    pub handshake_resend: Duration,
    /// ... for at most this long, then the evaluation fails (30 s).
    pub handshake_timeout: Duration,
    /// A digest of the simulation config this node runs; an evaluate
    /// request that names another is refused (empty: no check).
    pub fingerprint: String,
    /// Where its topics and services live (bare names by default); it
    /// announces itself with it on /kilobots/workers.
    pub namespace: Namespace,
    /// Settings the node cannot know itself (the experiment's name, the
    /// setting), shown to `ros2 param` beside its own (`sim.*`, `node.*`).
    pub parameters: Vec<Param>,
}

impl SimNodeOptions {
    /// The options of a simulator of `cfg`'s `setting` in namespace `ns`:
    /// its fingerprint, and the experiment and setting as parameters.
    pub fn for_setting(
        cfg: &kilobot_evolve::ExperimentConfig,
        setting: &kilobot_evolve::Setting,
        ns: Namespace,
    ) -> SimNodeOptions {
        SimNodeOptions {
            fingerprint: cfg.fingerprint(setting),
            namespace: ns,
            parameters: vec![
                Param::string("experiment", &cfg.name, "the experiment (preset or config file name)"),
                Param::string("setting", setting.to_string(), "the setting whose situation index scores the fitness"),
                Param::integer("seed", cfg.seed as i64, "the experiment's master seed"),
            ],
            ..SimNodeOptions::default()
        }
    }
}

impl Default for SimNodeOptions {
    fn default() -> Self {
        SimNodeOptions {
            tick_timeout: Duration::from_secs(2),
            handshake_resend: Duration::from_millis(100),
            handshake_timeout: Duration::from_secs(30),
            fingerprint: String::new(),
            namespace: Namespace::default(),
            parameters: Vec::new(),
        }
    }
}

/// What `ros2 param list /kilobot_sim` shows: the simulation config as the
/// config file spells it (`sim.arena.size_m`, ...), the node's own options
/// (`node.*`) and what its caller adds (the experiment, the setting).
pub(super) fn parameters(sim: &Simulation, opts: &SimNodeOptions) -> Vec<Param> {
    let mut p = opts.parameters.clone();
    p.extend(introspect::flatten(
        "sim",
        sim.config(),
        "the simulation config (MODEL.md), as the config file spells it",
    ));
    p.push(Param::string(
        "node.fingerprint",
        &opts.fingerprint,
        "digest of the config; evaluate requests naming another are refused",
    ));
    p.push(Param::string(
        "node.namespace",
        endpoint::node_namespace(&opts.namespace, "/"),
        "worker namespace of every topic and service (/ for bare names)",
    ));
    p.push(Param::integer(
        "node.tick_timeout_ms",
        opts.tick_timeout.as_millis() as i64,
        "how long a robot may stay silent within an evaluation",
    ));
    p.push(Param::integer(
        "node.handshake_timeout_ms",
        opts.handshake_timeout.as_millis() as i64,
        "how long the first tick waits for every robot",
    ));
    p.push(Param::integer("node.robots", sim.robot_count() as i64, "robots in the swarm"));
    p
}
