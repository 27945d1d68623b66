//! The graph beyond one process per role, on stock Linux: 50 controller
//! processes (one per robot, as a ROS 2 launch file with a `<node>` per
//! robot starts them) find the simulator and the GA without multicast on
//! the loopback interface and give the embedded run's bytes; and a graph on
//! loopback binds no socket beyond 127.0.0.1 (`ss -ulpn`), while `--lan`
//! does. Each runs in a network namespace of its own holding only `lo`
//! (no multicast flag, as Linux makes it), which needs root, as CI has.

mod graph;

use graph::{bin_dir, have_namespaces, in_namespace, one_graph_at_a_time, run};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

#[test]
fn fifty_controller_processes_without_loopback_multicast_give_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    if !have_namespaces() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let flags = "exp1a --setting N --trials 1 --generations 2 --ticks 300 --robots 50";
    run(Command::new(env!("CARGO_BIN_EXE_kilobots")).arg("evolve").args(flags.split(' ')).args([
        "-q",
        "--record",
        "none",
        "--out",
        d.join("emb").to_str().unwrap(),
    ]));
    let b = bin_dir();
    let bin = |name: &str| b.join(name).display().to_string();
    // The simulator and the GA first, then one process per robot; the
    // namespace's lo has no multicast, so only unicast probing finds peers.
    let script = format!(
        "! ip link show lo | grep -q MULTICAST || exit 3; \
         {sim} {flags} 2>/dev/null >/dev/null & NODES=$!; \
         {ga} {flags} -q --record none --out {out} & GA=$!; \
         for i in $(seq 0 49); do {ctl} exp1a --setting N --robot-count 50 --robots $i 2>/dev/null >/dev/null & NODES=\"$NODES $!\"; done; \
         wait $GA; status=$?; kill $NODES; exit $status",
        sim = bin("kilobot_sim_node"),
        ga = bin("ga_node"),
        ctl = bin("kilobot_controller_node"),
        out = d.join("ga").display(),
    );
    let started = Instant::now();
    let o = in_namespace(&script).stderr(Stdio::piped()).output().unwrap();
    assert_ne!(o.status.code(), Some(3), "the namespace's lo has multicast: the test would prove nothing");
    assert!(o.status.success(), "the 52-process graph failed: {}", String::from_utf8_lossy(&o.stderr));
    eprintln!("52 processes: {:.1} s", started.elapsed().as_secs_f64());
    let read = |p: &Path| std::fs::read(p.join("generations.csv")).unwrap();
    assert_eq!(read(&d.join("emb")), read(&d.join("ga")), "50 controller processes changed the results");
}

/// The local addresses of the UDP sockets `ss -ulpn` lists for the
/// `kilobots` processes of a graph started by `script` (in its namespace).
fn udp_sockets(extra: &str) -> Vec<String> {
    let dir = tempfile::tempdir().unwrap();
    let run = format!(
        "{bin} evolve exp1a --setting N --transport ros2 --trials 1 --generations 2 --ticks 100000 --robots 4 -q --record none {extra} --out {out} 2>/dev/null & \
         sleep 3; ss -ulpn; kill -9 $!",
        bin = env!("CARGO_BIN_EXE_kilobots"),
        out = dir.path().join("run").display(),
    );
    let o = in_namespace(&run).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(text.contains("State"), "ss -ulpn printed no table (is iproute2 installed?): {text}");
    text.lines()
        .filter(|l| l.contains("\"kilobots\""))
        .map(|l| l.split_whitespace().nth(3).unwrap().to_string())
        .collect()
}

#[test]
fn a_graph_on_loopback_binds_no_socket_beyond_127_0_0_1_and_lan_does() {
    let _serial = one_graph_at_a_time();
    if !have_namespaces() {
        return;
    }
    let local = udp_sockets("");
    assert!(local.len() >= 6, "too few sockets seen, the graph did not run: {local:?}");
    assert!(local.iter().all(|a| a.starts_with("127.0.0.1:")), "a loopback graph listens beyond loopback: {local:?}");
    // The same check sees the wildcard when the graph is told to use the LAN
    // (in this namespace, the LAN is nothing but lo).
    let lan = udp_sockets("--lan");
    assert!(lan.iter().any(|a| a.starts_with("0.0.0.0:")), "--lan binds no wildcard socket: {lan:?}");
}

/// UDP datagrams delivered in the current network namespace so far
/// (`InDatagrams` of `/proc/net/snmp`), read by the shell line this prints.
const UDP_DELIVERED: &str = "awk '/^Udp:/ { if (h) print $2; h = 1 }' /proc/net/snmp";

#[test]
fn an_idle_graph_of_twenty_processes_falls_quiet() {
    // Each DDS participant's reliable discovery writers are matched to its
    // own discovery readers too; when those never acknowledged (a loopback-only
    // participant could not reach itself), every writer heartbeated every
    // reader ten times a second for ever: 20 idle processes exchanged about
    // 22 600 datagrams a second, and 52 of them took both cores of this
    // machine before the first tick. Once discovery is done, what remains is
    // the periodic participant announcement: each process to each other one
    // every 10 s (about 80 datagrams a second here).
    let _serial = one_graph_at_a_time();
    if !have_namespaces() {
        return;
    }
    let ctl = bin_dir().join("kilobot_controller_node").display().to_string();
    let script = format!(
        "for i in $(seq 0 19); do {ctl} exp1a --setting N --robot-count 20 --robots $i >/dev/null 2>&1 & P=\"$P $!\"; done; \
         sleep 12; a=$({UDP_DELIVERED}); sleep 10; b=$({UDP_DELIVERED}); \
         alive=0; for p in $P; do kill -0 $p 2>/dev/null && alive=$((alive + 1)); done; kill $P; echo $alive $a $b"
    );
    let o = in_namespace(&script).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    let n: Vec<u64> = out.split_whitespace().map(|w| w.parse().unwrap()).collect();
    assert_eq!(n.len(), 3, "the script printed {out:?}");
    assert_eq!(n[0], 20, "not every controller process was still running");
    let per_s = (n[2] - n[1]) / 10;
    eprintln!("20 idle processes: {per_s} datagrams a second");
    assert!(n[1] > 0, "no datagram at all: the processes did not discover each other");
    assert!(per_s < 1000, "20 idle processes still exchange {per_s} datagrams a second");
}
