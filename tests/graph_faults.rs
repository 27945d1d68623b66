//! Faults of a ROS 2 graph of separate processes, as users run it (a
//! simulator node, a controller node and ga_node, on loopback DDS, a
//! domain of their own): a controller or the simulator killed in the middle
//! of an evaluation, and restarted, gives the run the embedded run's bytes;
//! a controller that stays dead ends the run with its robots named; a
//! second writer of one robot's commands is an error naming the robot; a
//! stop signal ends a GA that waits on a dead peer at once; a GA frozen
//! (SIGSTOP) past its lease goes on where it was after SIGCONT. Recovering
//! takes about 15 s: DDS forgets a killed process only when its lease (10 s,
//! `kilobot_ros::net::LEASE`) runs out (CONTROLLERS.md, "What a fault gives").
//! Over Zenoh (`--rmw zenoh`, through a router the simulator serves) too:
//! the killed and restarted controller, and a second writer, which is
//! named, and once it has gone the run gives the embedded bytes.

mod graph;

use graph::{Killed, bin_dir, free_endpoint, one_graph_at_a_time, run, wait_for_listener};
use kilobot_msgs as wire;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Evaluations of about a second each on this machine: long enough to kill a node in one.
const FLAGS: [&str; 11] =
    ["exp1a", "--setting", "N", "--trials", "1", "--generations", "4", "--ticks", "12000", "--robots", "8"];

/// Where a test's graph meets: a DDS domain of its own, or a Zenoh router
/// on a loopback port of its own, which the simulator serves (`--rmw zenoh
/// --zenoh-router`) and the other nodes connect to.
enum Net {
    Dds(u16),
    Zenoh(String),
}

impl Net {
    fn zenoh() -> Net {
        Net::Zenoh(free_endpoint())
    }

    /// A ROS 2 context on this graph, for the test's own nodes.
    fn context(&self) -> kilobot_ros::rmw::Context {
        match self {
            Net::Dds(domain) => {
                kilobot_ros::net::context_on(kilobot_ros::net::Reach::Localhost, *domain).unwrap().into()
            }
            Net::Zenoh(endpoint) => {
                let opts = kilobot_ros::net::ZenohOptions { connect: endpoint.clone(), serve_router: false };
                kilobot_ros::net::zenoh_context(&opts).unwrap().into()
            }
        }
    }
}

fn node(net: &Net, bin: &str, args: &[&str], stderr: &Path) -> Killed {
    let err = std::fs::File::create(stderr).unwrap();
    let mut cmd = Command::new(bin_dir().join(bin));
    cmd.args(args).stderr(err).stdout(Stdio::null());
    let serves_router = bin == "kilobot_sim_node";
    match net {
        Net::Dds(domain) => cmd.env("ROS_DOMAIN_ID", domain.to_string()),
        Net::Zenoh(endpoint) => {
            cmd.args(["--rmw", "zenoh", "--zenoh-connect", endpoint]).args(serves_router.then_some("--zenoh-router"))
        }
    };
    let child = Killed(cmd.spawn().unwrap());
    if let (Net::Zenoh(endpoint), true) = (net, serves_router) {
        wait_for_listener(endpoint);
    }
    child
}

fn sim(net: &Net, dir: &Path, name: &str) -> Killed {
    node(net, "kilobot_sim_node", &FLAGS, &dir.join(name))
}

fn controllers(net: &Net, dir: &Path, name: &str) -> Killed {
    node(net, "kilobot_controller_node", &["exp1a", "--setting", "N", "--robot-count", "8"], &dir.join(name))
}

fn ga(net: &Net, dir: &Path, extra: &[&str]) -> Killed {
    let out = dir.join("ga");
    let mut args: Vec<&str> = FLAGS.to_vec();
    args.extend(["-q", "--record", "none", "--out", out.to_str().unwrap()]);
    args.extend(extra);
    node(net, "ga_node", &args, &dir.join("ga.err"))
}

/// The embedded run's generations.csv for FLAGS.
fn embedded(dir: &Path) -> Vec<u8> {
    let out = dir.join("emb");
    run(Command::new(env!("CARGO_BIN_EXE_kilobots")).arg("evolve").args(FLAGS).args([
        "-q",
        "--record",
        "none",
        "--out",
        out.to_str().unwrap(),
    ]));
    std::fs::read(out.join("generations.csv")).unwrap()
}

/// Waits until ga_node has finished `n` generations (its checkpoint journal).
fn after_generations(dir: &Path, n: usize, ga: &mut Killed) {
    let journal = dir.join("ga/checkpoints/N_trial00.log");
    let deadline = Instant::now() + Duration::from_secs(120);
    while std::fs::read_to_string(&journal).map(|t| t.lines().count()).unwrap_or(0) < n {
        assert!(ga.0.try_wait().unwrap().is_none(), "ga_node ended early: {}", stderr(dir));
        assert!(Instant::now() < deadline, "ga_node finished no generation in 120 s");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn stderr(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("ga.err")).unwrap_or_default()
}

/// Waits for ga_node to exit, at most `limit`; its exit status.
fn exit_within(ga: &mut Killed, limit: Duration) -> std::process::ExitStatus {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(status) = ga.0.try_wait().unwrap() {
            return status;
        }
        assert!(Instant::now() < deadline, "ga_node still runs after {limit:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_controller_killed_mid_evaluation_is_named_and_when_restarted_the_run_ends_with_the_embedded_bytes() {
    controller_killed_and_restarted(&Net::Dds(81));
}

/// The same over Zenoh: the killed controller's session closes with its
/// process, and the restarted one is found by its liveliness tokens.
#[test]
fn over_zenoh_a_controller_killed_mid_evaluation_is_named_and_when_restarted_the_run_ends_with_the_embedded_bytes() {
    controller_killed_and_restarted(&Net::zenoh());
}

fn controller_killed_and_restarted(net: &Net) {
    let _serial = one_graph_at_a_time();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let want = embedded(d);
    let _sim = sim(net, d, "sim.err");
    let mut ctl = controllers(net, d, "ctl.err");
    let mut ga = ga(net, d, &[]);
    after_generations(d, 1, &mut ga);
    std::thread::sleep(Duration::from_millis(300)); // into the next evaluation
    ctl.0.kill().unwrap();
    let killed = Instant::now();
    // Named within the graph's timeouts (see the stop-signal test below for
    // the 30 s handshake, should the kill land before the first tick).
    while !stderr(d).contains("controller for robots 0-7 silent since tick") {
        assert!(killed.elapsed() < Duration::from_secs(45), "the silent controller was not named: {}", stderr(d));
        std::thread::sleep(Duration::from_millis(20));
    }
    let _again = controllers(net, d, "ctl2.err");
    let status = exit_within(&mut ga, Duration::from_secs(240));
    assert!(status.success(), "the run did not recover: {}", stderr(d));
    assert_eq!(std::fs::read(d.join("ga/generations.csv")).unwrap(), want, "a repeated evaluation changed the results");
}

#[test]
fn a_controller_that_stays_dead_ends_the_run_with_its_robots_named() {
    let _serial = one_graph_at_a_time();
    let net = Net::Dds(82);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let _sim = sim(&net, d, "sim.err");
    let mut ctl = controllers(&net, d, "ctl.err");
    let mut ga = ga(&net, d, &["--rejoin-timeout", "5"]);
    after_generations(d, 1, &mut ga);
    ctl.0.kill().unwrap();
    let status = exit_within(&mut ga, Duration::from_secs(60));
    assert!(!status.success(), "a run without controllers succeeded");
    let err = stderr(d);
    assert!(err.contains("controller for robots 0-7 did not answer set_lut within 5s"), "{err}");
    // Whether the kill came during an evaluation or while the next LUTs were
    // being loaded, the GA first waited for the controller to come back.
    assert!(err.contains("loading their LUTs again"), "{err}");
    // What had run is kept: the first generation's row.
    let rows = std::fs::read_to_string(d.join("ga/checkpoints/N_trial00.log")).unwrap();
    assert!(!rows.is_empty());
}

#[test]
fn a_stop_signal_while_the_ga_waits_on_a_dead_controller_ends_the_run_at_once_keeping_what_ran() {
    let _serial = one_graph_at_a_time();
    let net = Net::Dds(84);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let _sim = sim(&net, d, "sim.err");
    let mut ctl = controllers(&net, d, "ctl.err");
    let mut ga = ga(&net, d, &[]);
    after_generations(d, 1, &mut ga);
    ctl.0.kill().unwrap();
    let killed = Instant::now();
    // The GA hears of it within the graph's timeouts: 2 s without a tick's
    // command, 5 s without a set_lut answer, or, when the kill lands between
    // the LUTs' loading and the evaluation's first tick, the simulator's 30 s
    // handshake (a window of milliseconds, which a run of this test once hit).
    while !stderr(d).contains("loading their LUTs again") {
        assert!(killed.elapsed() < Duration::from_secs(45), "the GA did not notice the dead controller: {}", stderr(d));
        std::thread::sleep(Duration::from_millis(20));
    }
    // It now waits up to --rejoin-timeout (90 s) for the controller; SIGTERM ends that wait.
    run(Command::new("kill").args(["-TERM", &ga.0.id().to_string()]));
    let status = exit_within(&mut ga, Duration::from_secs(10));
    assert_eq!(status.code(), Some(143), "{}", stderr(d));
    let rows = std::fs::read_to_string(d.join("ga/generations.csv")).unwrap();
    assert!(rows.lines().count() >= 2, "the finished generation was not written: {rows}");
}

#[test]
fn a_simulator_killed_mid_evaluation_and_restarted_gives_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    let net = Net::Dds(83);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let want = embedded(d);
    let mut first = sim(&net, d, "sim.err");
    let _ctl = controllers(&net, d, "ctl.err");
    let mut ga = ga(&net, d, &[]);
    after_generations(d, 1, &mut ga);
    std::thread::sleep(Duration::from_millis(300));
    first.0.kill().unwrap();
    first.0.wait().unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let _again = sim(&net, d, "sim2.err");
    let status = exit_within(&mut ga, Duration::from_secs(240));
    assert!(status.success(), "the run did not recover: {}", stderr(d));
    assert_eq!(
        std::fs::read(d.join("ga/generations.csv")).unwrap(),
        want,
        "the restarted simulator changed the results"
    );
}

/// A stranger publishing well-formed commands for robot 3 on `net`, with
/// the node and context its publisher lives in (dropped in this order).
struct Stranger {
    publisher: kilobot_ros::rmw::Publisher<wire::MotorCommand>,
    _node: kilobot_ros::rmw::Node,
    _context: kilobot_ros::rmw::Context,
}

impl Stranger {
    fn new(net: &Net) -> Stranger {
        let context = net.context();
        let mut node = context.node("/", "stranger", false).unwrap();
        let topic = wire::topics::Topic::Robot(3, wire::topics::RobotTopic::MotorCmd);
        let qos = kilobot_ros::qos::of(topic.delivery());
        let publisher = node.publisher::<wire::MotorCommand>(&topic.name(), &qos).unwrap();
        Stranger { publisher, _node: node, _context: context }
    }

    /// Publishes a command every 2 ms, ticks counting up, until `done`
    /// says so (within 120 s); what `done` returned.
    fn publish_until<T>(&self, what: &str, mut done: impl FnMut() -> Option<T>) -> T {
        let deadline = Instant::now() + Duration::from_secs(120);
        let mut tick = 0;
        loop {
            if let Some(t) = done() {
                return t;
            }
            assert!(Instant::now() < deadline, "{what} within 120 s");
            let _ = self.publisher.publish(wire::MotorCommand { tick, left: 1.0, right: 0.0 });
            tick += 1;
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

#[test]
fn a_second_writer_of_one_robots_commands_is_an_error_naming_the_robot() {
    let _serial = one_graph_at_a_time();
    let net = Net::Dds(84);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let stranger = Stranger::new(&net);
    let _sim = sim(&net, d, "sim.err");
    let _ctl = controllers(&net, d, "ctl.err");
    let mut ga = ga(&net, d, &[]);
    let status = stranger.publish_until("the run did not end beside a second writer", || ga.0.try_wait().unwrap());
    assert!(!status.success(), "a run steered by a stranger succeeded");
    let err = stderr(d);
    assert!(err.contains("robot 3 has two command publishers"), "{err}");
}

/// Over Zenoh ga_node hands every evaluation out as to a worker
/// (`--workers`): the second writer is named, the evaluation it spoiled
/// runs again, and once the stranger has gone the run ends with the
/// embedded run's bytes (an evaluation that any stranger's command reached
/// counts for nothing).
#[test]
fn over_zenoh_a_second_writer_is_named_and_once_it_has_gone_the_run_gives_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    let net = Net::zenoh();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let want = embedded(d);
    let _sim = sim(&net, d, "sim.err");
    let stranger = Stranger::new(&net);
    let _ctl = controllers(&net, d, "ctl.err");
    let mut ga = ga(&net, d, &[]);
    stranger.publish_until("the second writer was not named", || {
        assert!(ga.0.try_wait().unwrap().is_none(), "ga_node ended beside a second writer: {}", stderr(d));
        stderr(d).contains("robot 3 has two command publishers").then_some(())
    });
    drop(stranger);
    let status = exit_within(&mut ga, Duration::from_secs(240));
    assert!(status.success(), "the run did not go on once the stranger had gone: {}", stderr(d));
    assert_eq!(std::fs::read(d.join("ga/generations.csv")).unwrap(), want, "the stranger changed the results");
}

#[test]
fn a_ga_node_frozen_past_its_lease_goes_on_and_the_run_gives_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    let net = Net::Dds(86);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let want = embedded(d);
    let _sim = sim(&net, d, "sim.err");
    let _ctl = controllers(&net, d, "ctl.err");
    let mut ga = ga(&net, d, &[]);
    after_generations(d, 1, &mut ga);
    // Frozen, not dead, for longer than its 10 s lease: the simulator and
    // the controllers drop its participant, and its own wait for events is
    // interrupted when it continues. It must find them again by itself.
    let pid = ga.0.id() as i32;
    // SAFETY: kill(2) on our own child, not yet reaped.
    unsafe { libc::kill(pid, libc::SIGSTOP) };
    std::thread::sleep(kilobot_ros::net::LEASE + Duration::from_secs(5));
    // SAFETY: as above.
    unsafe { libc::kill(pid, libc::SIGCONT) };
    let status = exit_within(&mut ga, Duration::from_secs(180));
    assert!(status.success(), "the run did not go on after the freeze: {}", stderr(d));
    assert_eq!(std::fs::read(d.join("ga/generations.csv")).unwrap(), want, "the freeze changed the results");
}
