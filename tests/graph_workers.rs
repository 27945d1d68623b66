//! Evaluations spread over several simulator workers, as users run them:
//! each worker a `kilobot_sim_node --namespace sim_<k>` with its
//! `kilobot_controller_node --namespace sim_<k>`, and one `ga_node
//! --workers` dispatching to every worker it hears on /kilobots/workers.
//! Whatever ran where, the run gives the embedded run's generations.csv and
//! bag, byte for byte: with three workers (and a fourth, started with other
//! flags, refused by name), with one of them SIGKILLed mid-run and another
//! joining after the run began, and over two
//! "hosts": two network namespaces joined by a veth pair with link-local
//! addresses, a worker in each, also when the link between them goes down
//! for longer than the DDS lease and comes back (the partition heals with no
//! restart). A stop signal ends a ga_node that waits for a worker at once. Every test runs in network namespaces of its own
//! (root, as CI has), so no DDS traffic leaves them.

mod graph;

use graph::{bin_dir, done_by, have_namespaces, in_namespace, one_graph_at_a_time, run};
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// Clonal evaluation: 10 evaluations a generation, 60 in the run, to spread.
const FLAGS: &str = "exp1a --setting N --trials 2 --generations 3 --ticks 300 --robots 10 --evaluation clonal --seed 7";

fn bin(name: &str) -> String {
    bin_dir().join(name).display().to_string()
}

/// Shell lines starting worker `ns` (simulator and controllers) with
/// `flags` and `net` (e.g. --lan-address A). Each process starts 0.3 s
/// after the one before, as `launch_scripts/evolve.sh` starts them:
/// rustdds participants started at the same instant sometimes never
/// discover each other (ARCHITECTURE.md, "Decisions": starting participants).
fn worker(ns: &str, flags: &str, net: &str, dir: &Path) -> String {
    format!(
        "{sim} {flags} --namespace {ns} {net} -q 2>{d}/{ns}.sim.err >/dev/null & NODES=\"$NODES $!\"; sleep 0.3; \
         {ctl} exp1a --setting N --robot-count 10 --namespace {ns} {net} 2>{d}/{ns}.ctl.err >/dev/null & NODES=\"$NODES $!\"; sleep 0.3; ",
        sim = bin("kilobot_sim_node"),
        ctl = bin("kilobot_controller_node"),
        d = dir.display(),
    )
}

/// The shell line running ga_node over `workers` workers (it waits for them all) into `out`.
fn ga_node(flags: &str, workers: usize, net: &str, out: &Path) -> String {
    format!("{} {flags} --workers --min-workers {workers} {net} --out {} 2>&1", bin("ga_node"), out.display())
}

/// The embedded run of `flags` into `dir/emb`: its generations.csv and bag.
fn embedded(flags: &str, dir: &Path) -> (Vec<u8>, Vec<u8>) {
    let out = dir.join("emb");
    run(Command::new(env!("CARGO_BIN_EXE_kilobots")).arg("evolve").args(flags.split(' ')).args([
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]));
    outputs(&out)
}

fn outputs(out: &Path) -> (Vec<u8>, Vec<u8>) {
    let read = |f: &str| std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{}/{f}: {e}", out.display()));
    (read("generations.csv"), read("bag/bag_0.mcap"))
}

/// Runs `cmd` to its end, its output captured.
fn captured(mut cmd: Command) -> Output {
    cmd.stderr(Stdio::piped()).stdout(Stdio::piped()).output().unwrap()
}

/// Runs `script` in a network namespace of its own, its output captured.
fn in_own_namespace(script: &str) -> Output {
    captured(in_namespace(&format!("NODES= && {script}")))
}

/// What a run printed, with every node's stderr in `dir` after it.
fn text(o: &Output, dir: &Path) -> String {
    let mut t = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let mut logs: Vec<_> = std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect();
    logs.sort();
    for p in logs.iter().filter(|p| p.extension().is_some_and(|e| e == "err")) {
        let log = std::fs::read_to_string(p).unwrap_or_default();
        t += &format!("--- {}:\n{log}", p.file_name().unwrap().to_string_lossy());
    }
    t
}

#[test]
fn three_workers_give_the_embedded_bytes_and_a_worker_with_other_flags_is_refused() {
    let _serial = one_graph_at_a_time();
    if !have_namespaces() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let expected = embedded(FLAGS, d);
    let other = FLAGS.replace("--ticks 300", "--ticks 200");
    let script = format!(
        "{}{}{}{}{}; status=$?; kill $NODES; exit $status",
        worker("sim_0", FLAGS, "", d),
        worker("sim_1", FLAGS, "", d),
        worker("sim_2", FLAGS, "", d),
        worker("sim_x", &other, "", d),
        ga_node(FLAGS, 3, "", &d.join("ga")),
    );
    let o = in_own_namespace(&script);
    let log = text(&o, d);
    assert!(o.status.success(), "ga_node over 3 workers failed:\n{log}");
    assert!(outputs(&d.join("ga")) == expected, "3 workers: generations.csv or bag differ from the embedded run's");
    for ns in ["/sim_0", "/sim_1", "/sim_2"] {
        assert!(done_by(&log, ns) > 0, "{ns} ran nothing:\n{log}");
    }
    // Refused by name, with both fingerprints.
    let refusal = log.lines().find(|l| l.contains("refused worker /sim_x")).unwrap_or_else(|| panic!("{log}"));
    let theirs = refusal.split("it simulates configuration ").nth(1).unwrap().split(' ').next().unwrap();
    let ours = refusal.split("but this run is ").nth(1).unwrap().split(' ').next().unwrap();
    assert!(!theirs.is_empty() && !ours.is_empty() && theirs != ours, "{refusal}");
    assert!(!log.contains("/sim_x joined"), "{log}");
}

#[test]
fn a_worker_killed_mid_run_gives_its_evaluation_to_another_and_one_joining_late_gets_work() {
    let _serial = one_graph_at_a_time();
    if !have_namespaces() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Longer evaluations (half a second each), so that the kill lands in one.
    let flags = FLAGS.replace("--ticks 300", "--ticks 3000");
    let expected = embedded(&flags, d);
    let journal = d.join("ga/checkpoints/N_trial00.log");
    let script = format!(
        "{w0}{w1}{w2} VICTIMS=$(echo $NODES | cut -d' ' -f3,4); \
         {ga} > {d}/ga.log & GA=$!; \
         t=0; while [ \"$(cat {journal} 2>/dev/null | wc -l)\" -lt 1 ]; do sleep 0.05; t=$((t+1)); [ $t -gt 2400 ] && exit 4; done; \
         kill -9 $VICTIMS; {late} wait $GA; status=$?; kill $NODES 2>/dev/null; cat {d}/ga.log; exit $status",
        w0 = worker("sim_0", &flags, "", d),
        w1 = worker("sim_1", &flags, "", d),
        w2 = worker("sim_2", &flags, "", d),
        late = worker("sim_3", &flags, "", d),
        ga = ga_node(&flags, 3, "", &d.join("ga")),
        d = d.display(),
        journal = journal.display(),
    );
    let o = in_own_namespace(&script);
    let log = text(&o, d);
    assert_ne!(o.status.code(), Some(4), "ga_node finished no generation in 120 s:\n{log}");
    assert!(o.status.success(), "ga_node with a worker killed failed:\n{log}");
    assert!(outputs(&d.join("ga")) == expected, "a killed worker changed generations.csv or the bag:\n{log}");
    assert!(log.contains("worker /sim_1: evaluation"), "the killed worker's evaluation was not handed on:\n{log}");
    assert!(log.contains("it goes to another worker"), "{log}");
    assert!(done_by(&log, "/sim_3") > 0, "the worker that joined late got no work:\n{log}");
}

#[test]
fn a_stop_signal_while_ga_node_waits_for_a_worker_ends_the_run_at_once() {
    let _serial = one_graph_at_a_time();
    if !have_namespaces() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let flags = FLAGS.replace("--ticks 300", "--ticks 3000");
    let journal = d.join("ga/checkpoints/N_trial00.log");
    // The only worker's controllers die: its evaluations wait for a worker
    // that never comes; SIGTERM must end that wait (exit 143) within 10 s.
    let script = format!(
        "{w0} CTL=$(echo $NODES | cut -d' ' -f2); {ga} > {d}/ga.log & GA=$!; \
         t=0; while [ \"$(cat {journal} 2>/dev/null | wc -l)\" -lt 1 ]; do sleep 0.05; t=$((t+1)); [ $t -gt 2400 ] && exit 4; done; \
         kill -9 $CTL; sleep 3; kill -TERM $GA; s=$(date +%s); wait $GA; status=$?; e=$(date +%s); \
         kill $NODES 2>/dev/null; cat {d}/ga.log; echo \"stopped after $((e - s)) s, status $status\"; [ $((e - s)) -le 10 ] && exit $status; exit 5",
        w0 = worker("sim_0", &flags, "", d),
        ga = ga_node(&flags, 1, "", &d.join("ga")),
        d = d.display(),
        journal = journal.display(),
    );
    let o = in_own_namespace(&script);
    let log = text(&o, d);
    assert_ne!(o.status.code(), Some(4), "ga_node finished no generation in 120 s:\n{log}");
    assert_ne!(o.status.code(), Some(5), "SIGTERM did not end ga_node within 10 s:\n{log}");
    assert_eq!(o.status.code(), Some(143), "{log}");
    let rows = std::fs::read_to_string(d.join("ga/generations.csv")).unwrap();
    assert!(rows.lines().count() >= 2, "the finished generation was not written: {rows}");
}

#[test]
fn two_hosts_joined_by_a_veth_pair_give_the_embedded_bytes() {
    let _serial = one_graph_at_a_time();
    if !graph::have_root_namespaces() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let expected = embedded(FLAGS, d);
    let hosts = graph::TwoHosts::new();
    let [a, b] = &hosts.names;
    let (net_a, net_b) = ("--lan-address 169.254.77.1", "--lan-address 169.254.77.2");
    // The worker of host B, in its namespace; host A's worker and ga_node in A's.
    let in_b =
        worker("sim_1", FLAGS, net_b, d).replace(&bin("kilobot_"), &format!("ip netns exec {b} {}", bin("kilobot_")));
    let in_a =
        worker("sim_0", FLAGS, net_a, d).replace(&bin("kilobot_"), &format!("ip netns exec {a} {}", bin("kilobot_")));
    let script = format!(
        "NODES=; {in_b}{in_a} ip netns exec {a} {}; status=$?; kill $NODES; wait; exit $status",
        ga_node(FLAGS, 2, net_a, &d.join("ga"))
    );
    let mut sh = Command::new("sh");
    sh.args(["-c", &script]);
    let o = captured(sh);
    let log = text(&o, d);
    assert!(o.status.success(), "ga_node over two hosts failed:\n{log}");
    assert!(outputs(&d.join("ga")) == expected, "two hosts: generations.csv or bag differ from the embedded run's");
    assert!(done_by(&log, "/sim_1") > 0, "the other host's worker ran nothing:\n{log}");
    assert!(done_by(&log, "/sim_0") > 0, "this host's worker ran nothing:\n{log}");
}

#[test]
fn a_partition_longer_than_the_lease_heals_without_a_restart() {
    let _serial = one_graph_at_a_time();
    if !graph::have_root_namespaces() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Evaluations of half a second, 30 of them: the cut lands inside the run.
    let flags = FLAGS.replace("--ticks 300", "--ticks 3000");
    let expected = embedded(&flags, d);
    let hosts = graph::TwoHosts::new();
    let [a, b] = &hosts.names;
    let journal = d.join("ga/checkpoints/N_trial00.log");
    // The only worker on host B; ga_node on host A. After the first
    // generation, B's link goes down for 15 s (past the 10 s lease: each
    // side drops the other's participant), then up again; only the link
    // changes, no process is restarted.
    let in_b = worker("sim_1", &flags, "--lan-address 169.254.77.2", d)
        .replace(&bin("kilobot_"), &format!("ip netns exec {b} {}", bin("kilobot_")));
    let vb = graph::TwoHosts::link(1);
    let script = format!(
        "NODES=; {in_b} ip netns exec {a} {ga} > {d}/ga.log & GA=$!; \
         t=0; while [ \"$(cat {journal} 2>/dev/null | wc -l)\" -lt 1 ]; do sleep 0.05; t=$((t+1)); [ $t -gt 2400 ] && exit 4; done; \
         ip -n {b} link set {vb} down; sleep 15; ip -n {b} link set {vb} up; ip -n {b} route replace 224.0.0.0/4 dev {vb}; \
         wait $GA; status=$?; kill $NODES; wait; cat {d}/ga.log; exit $status",
        ga = ga_node(&flags, 1, "--lan-address 169.254.77.1", &d.join("ga")),
        d = d.display(),
        journal = journal.display(),
    );
    let mut sh = Command::new("sh");
    sh.args(["-c", &script]);
    let o = captured(sh);
    let log = text(&o, d);
    assert_ne!(o.status.code(), Some(4), "ga_node finished no generation in 120 s:\n{log}");
    assert!(o.status.success(), "the run did not survive the partition:\n{log}");
    assert!(log.contains("worker /sim_1: evaluation"), "the partition was not noticed:\n{log}");
    assert!(log.matches("worker /sim_1 joined").count() >= 2, "the worker was not taken back:\n{log}");
    assert!(outputs(&d.join("ga")) == expected, "the partition changed generations.csv or the bag:\n{log}");
}
