//! What the system tests share: the node binaries, running a command,
//! killing a child when a test fails, one graph at a time, network
//! namespaces, and skipping a test that needs what this machine lacks.

#![allow(dead_code)] // each test binary uses its own part

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};

/// The folder of the node binaries (the `kilobots` binary's own). They are
/// other packages of the workspace: `cargo test --workspace` builds them
/// (each node package has tests of its own), and so does this, once, with
/// the same targets and so the same features: a no-op after the workspace
/// build, a fresh build when this test runs alone.
pub fn bin_dir() -> PathBuf {
    static BUILT: std::sync::Once = std::sync::Once::new();
    let dir = Path::new(env!("CARGO_BIN_EXE_kilobots")).parent().unwrap().to_path_buf();
    BUILT.call_once(|| {
        let profile =
            if dir.ends_with("debug") { "dev".to_string() } else { dir.file_name().unwrap().to_string_lossy().into() };
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut build = Command::new(cargo);
        without_this_tests_cargo_variables(&mut build);
        let status = build
            .args(["build", "--profile", &profile, "--workspace", "--lib", "--bins", "--tests", "--examples"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .status()
            .expect("cargo runs");
        assert!(status.success(), "building the node binaries failed");
    });
    dir
}

/// Leaves out of `cmd`'s environment the variables cargo set for this test
/// (CARGO_MANIFEST_DIR, CARGO_PKG_*, ...), which are not those of a build
/// `cmd` runs: ring's build script reruns when CARGO_MANIFEST_DIR changes,
/// and with it everything above ring (rustdds, ...), two minutes each time
/// an outer and an inner build take turns.
pub fn without_this_tests_cargo_variables(cmd: &mut Command) {
    for (name, _) in std::env::vars_os() {
        let name = name.to_string_lossy();
        let set_for_this_test = ["CARGO_PKG_", "CARGO_MANIFEST_", "CARGO_CRATE_", "CARGO_BIN_", "CARGO_PRIMARY_"]
            .iter()
            .any(|p| name.starts_with(p))
            || ["CARGO_TARGET_TMPDIR", "CARGO_RUSTC_CURRENT_DIR", "OUT_DIR"].contains(&&*name);
        if set_for_this_test {
            cmd.env_remove(&*name);
        }
    }
}

pub fn run(mut cmd: impl std::borrow::BorrowMut<Command>) -> Output {
    let cmd = cmd.borrow_mut();
    let o = cmd.output().expect("the command runs");
    assert!(o.status.success(), "{cmd:?} failed:\n{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// The small run the graph tests evolve: exp1a's N setting, 10 robots,
/// 300 ticks, 3 generations, seed 7, `trials` trials.
pub const fn small_run(trials: &'static str) -> [&'static str; 13] {
    [
        "exp1a",
        "--setting",
        "N",
        "--trials",
        trials,
        "--generations",
        "3",
        "--ticks",
        "300",
        "--robots",
        "10",
        "--seed",
        "7",
    ]
}

/// One graph at a time: on a 2-core machine, several lockstep graphs at
/// once starve each other's recorders (a reliable writer keeps only its
/// last 16 samples to resend), which made recordings lose messages.
pub fn one_graph_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// Kills the child when dropped, so that a failing test leaves no process behind.
pub struct Killed(pub Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A test that needs what this machine lacks skips, saying in one line
/// what is missing, unless `KILOBOTS_NO_SKIP` is set (as `.ci/run` sets it):
/// then it fails, so that CI runs every test. The line goes to stderr
/// directly, past the test harness's capture, so `cargo test` shows it.
pub fn skip(what: &str) {
    if std::env::var_os("KILOBOTS_NO_SKIP").is_some_and(|v| !v.is_empty() && v != "0") {
        panic!("{what}; KILOBOTS_NO_SKIP is set, so this is a failure, not a skip");
    }
    use std::io::Write;
    let test = std::thread::current().name().unwrap_or("a test").to_string();
    let _ = writeln!(std::io::stderr().lock(), "skipped: {test}: {what}");
}

/// How this process can make a network namespace: as root (`unshare -n`),
/// or inside a user namespace of its own (`unshare -rn`), or not at all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Namespaces {
    Root,
    User,
}

pub fn namespaces() -> Option<Namespaces> {
    static KIND: std::sync::OnceLock<Option<Namespaces>> = std::sync::OnceLock::new();
    *KIND.get_or_init(|| {
        let works = |flags: &str| {
            Command::new("unshare")
                .args([flags, "sh", "-c", "ip link set lo up"])
                .stderr(std::process::Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        };
        if works("-n") {
            Some(Namespaces::Root)
        } else if works("-rn") {
            Some(Namespaces::User)
        } else {
            None
        }
    })
}

/// `sh -c script` in a fresh network namespace holding only `lo`, up (no
/// multicast flag, as Linux makes it); nothing it starts reaches any other
/// address. Call [`have_namespaces`] first.
pub fn in_namespace(script: &str) -> Command {
    let flags = if namespaces() == Some(Namespaces::Root) { "-n" } else { "-rn" };
    let mut c = Command::new("unshare");
    c.args([flags, "sh", "-c", &format!("ip link set lo up && {script}")]);
    c
}

/// Whether network namespaces can be made here (as root, or through a user
/// namespace, which unprivileged users get where the kernel allows it);
/// skips the test, saying why, where not.
pub fn have_namespaces() -> bool {
    let ok = namespaces().is_some();
    if !ok {
        skip(
            "this test runs its graph in a network namespace, and neither `unshare -n` (root) nor `unshare -rn` (a user namespace) works here",
        );
    }
    ok
}

/// Whether this process may make network namespaces of its own threads and
/// named ones (`ip netns`), which only root may; skips the test, saying
/// why, where not.
pub fn have_root_namespaces() -> bool {
    let ok = namespaces() == Some(Namespaces::Root);
    if !ok {
        skip(
            "this test makes network namespaces inside its own process or with `ip netns`, which needs root (`unshare -n`)",
        );
    }
    ok
}

/// Runs `f` on a thread of its own in a fresh network namespace holding
/// only `lo`, up: every socket the thread opens (DDS participants of this
/// test process included) and every process it starts lives there, so
/// nothing reaches another address or another test's graph.
/// Call [`have_root_namespaces`] first.
pub fn in_own_network_namespace<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    std::thread::scope(|s| {
        s.spawn(|| {
            // SAFETY: unshare(2) with CLONE_NEWNET changes only this thread's network namespace.
            let rc = unsafe { libc::unshare(libc::CLONE_NEWNET) };
            assert_eq!(rc, 0, "unshare(CLONE_NEWNET): {}", std::io::Error::last_os_error());
            let up = Command::new("ip").args(["link", "set", "lo", "up"]).status().expect("ip runs");
            assert!(up.success(), "bringing lo up in the new namespace");
            f()
        })
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e))
    })
}

/// Checks a GA run against the evaluations a third-party peer served (the
/// Cyclone DDS and the Zenoh peers under tests/): `peer_stdout` has one
/// JSON line per evaluation, `{"fitness": [...], "mean_light_distance_m":
/// ...}`, each robot's fitness the sum of the 20 genes last loaded into
/// it; `out`'s generations.csv must report exactly those answers, and mean
/// genes that give those sums over `robots` robots.
pub fn assert_generations_are_the_peers_answers(out: &Path, peer_stdout: &str, robots: usize) {
    let answers: Vec<serde_json::Value> = peer_stdout.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let csv = std::fs::read_to_string(out.join("generations.csv")).unwrap();
    let mut rows = csv.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col =
        |row: &[&str], name: &str| -> f64 { row[header.iter().position(|h| *h == name).unwrap()].parse().unwrap() };
    let rows: Vec<Vec<&str>> = rows.map(|r| r.split(',').collect()).collect();
    assert_eq!(rows.len(), answers.len(), "a row per evaluation the peer answered: {csv}\n{peer_stdout}");
    assert!(!rows.is_empty(), "no generations: {csv}");
    for (row, answer) in rows.iter().zip(&answers) {
        let fitness: Vec<f64> = answer["fitness"].as_array().unwrap().iter().map(|f| f.as_f64().unwrap()).collect();
        assert_eq!(fitness.len(), robots, "{peer_stdout}");
        let sum: f64 = fitness.iter().sum();
        assert_eq!(col(row, "group_performance"), sum, "{csv}");
        assert_eq!(col(row, "best_fitness"), fitness.iter().copied().fold(f64::MIN, f64::max));
        assert_eq!(col(row, "mean_light_distance_m"), answer["mean_light_distance_m"].as_f64().unwrap());
        // The peer's fitness is the sum of each robot's 20 genes: the LUTs
        // it was sent are the ones whose mean the GA reports.
        let mean_gene = (col(row, "mean_left") + col(row, "mean_right")) / 2.0;
        assert!((sum - 20.0 * robots as f64 * mean_gene).abs() < 1e-9, "{sum} vs {mean_gene}: {csv}");
    }
}

/// Two network namespaces ("hosts") joined by a veth pair, deleted on drop.
pub struct TwoHosts {
    pub names: [String; 2],
}

impl TwoHosts {
    /// The veth end of host `i` (0: A, 1: B).
    pub fn link(i: usize) -> String {
        format!("kbv{}{}", ['a', 'b'][i], std::process::id() % 100_000)
    }

    pub fn new() -> TwoHosts {
        let id = std::process::id();
        let names = [format!("kbw_a{id}"), format!("kbw_b{id}")];
        let (va, vb) = (TwoHosts::link(0), TwoHosts::link(1));
        let hosts = TwoHosts { names: names.clone() };
        let [a, b] = &names;
        let script = format!(
            "set -e; ip netns add {a}; ip netns add {b}; ip link add {va} type veth peer name {vb}; \
             ip link set {va} netns {a}; ip link set {vb} netns {b}; \
             ip -n {a} addr add 169.254.77.1/16 dev {va}; ip -n {b} addr add 169.254.77.2/16 dev {vb}; \
             for n in {a} {b}; do ip -n $n link set lo up; done; \
             ip -n {a} link set {va} up; ip -n {b} link set {vb} up; \
             ip -n {a} route add 224.0.0.0/4 dev {va}; ip -n {b} route add 224.0.0.0/4 dev {vb}"
        );
        let o = Command::new("sh").args(["-c", &script]).output().unwrap();
        assert!(o.status.success(), "making two namespaces with a veth pair: {}", String::from_utf8_lossy(&o.stderr));
        hosts
    }
}

impl Drop for TwoHosts {
    fn drop(&mut self) {
        for n in &self.names {
            let _ = Command::new("ip").args(["netns", "del", n]).status();
        }
    }
}

/// How many evaluations ga_node's last summary line says `ns` finished.
pub fn done_by(log: &str, ns: &str) -> u64 {
    let line = log.lines().rev().find(|l| l.contains("evaluations per worker:")).unwrap_or_else(|| panic!("{log}"));
    let after = line.split(&format!("{ns} ")).nth(1).unwrap_or_else(|| panic!("{ns} not in: {line}"));
    after.split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
}

/// Waits (up to 30 s) until something listens on the TCP `endpoint`
/// (`tcp/127.0.0.1:PORT`): the router, before its peers start.
pub fn wait_for_listener(endpoint: &str) {
    let addr = endpoint.trim_start_matches("tcp/");
    let start = std::time::Instant::now();
    while std::net::TcpStream::connect(addr).is_err() {
        assert!(start.elapsed() < std::time::Duration::from_secs(30), "nothing listens on {endpoint}");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// A loopback TCP endpoint that no one listens on now.
pub fn free_endpoint() -> String {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    format!("tcp/127.0.0.1:{port}")
}
