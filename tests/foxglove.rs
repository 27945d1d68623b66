//! Watching a run live in Foxglove: `kilobots evolve --foxglove` and
//! `kilobots replay BAG --foxglove` serve the Foxglove WebSocket protocol
//! (the Foxglove SDK's server). Foxglove's own client library
//! (tests/foxglove_watch.mjs: @foxglove/ws-protocol over ws, messages
//! decoded by @foxglove/rosmsg2-serialization; pinned in tests/package.json)
//! receives the very messages of the run's bag, byte for byte, with their
//! recorded times; clients that read slowly, never read, come ten at a
//! time or send garbage change nothing in the results and stop nothing.

mod graph;

use kilobot_bag::BagReader;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The client script, where node and its packages are installed; None,
/// and the test skipped, where not.
fn foxglove_client() -> Option<PathBuf> {
    let tests = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let packages = ["@foxglove/ws-protocol", "ws", "@foxglove/rosmsg", "@foxglove/rosmsg2-serialization"];
    let node = Command::new("node").arg("--version").stdout(Stdio::null()).status().is_ok_and(|s| s.success());
    if node && packages.iter().all(|p| tests.join("node_modules").join(p).is_dir()) {
        Some(tests.join("foxglove_watch.mjs"))
    } else {
        graph::skip("needs node with Foxglove's client library: npm ci --prefix tests");
        None
    }
}

/// A small run: 2 trials of 3 generations, 6 robots, 200 ticks.
const RUN: [&str; 14] = [
    "evolve",
    "exp1a",
    "--setting",
    "N",
    "--trials",
    "2",
    "--generations",
    "3",
    "--ticks",
    "200",
    "--robots",
    "6",
    "--seed",
    "5",
];

/// Starts `kilobots ARGS` and reads its stderr up to the line naming the
/// Foxglove server's URL; the rest of stderr is drained on a thread.
fn start_serving(args: &[&str]) -> (graph::Killed, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_kilobots"));
    cmd.args(args).stdout(Stdio::null());
    serving(&mut cmd)
}

/// Starts `cmd` (its stderr piped) and reads its stderr up to the line
/// naming the Foxglove server's URL; the rest is drained on a thread.
fn serving(cmd: &mut Command) -> (graph::Killed, String) {
    let mut child: Child = cmd.stderr(Stdio::piped()).spawn().expect("the command starts");
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut seen = String::new();
    let url = loop {
        let line = lines.next().unwrap_or_else(|| panic!("it ended before serving:\n{seen}")).unwrap();
        seen.push_str(&line);
        seen.push('\n');
        if let Some(at) = line.find("ws://") {
            break line[at..].split_whitespace().next().unwrap().to_string();
        }
    };
    std::thread::spawn(move || for _ in lines {});
    (graph::Killed(child), url)
}

/// Waits for `child` to exit, for at most `limit`; its exit status.
fn wait(child: &mut graph::Killed, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.0.try_wait().unwrap() {
            return s;
        }
        assert!(start.elapsed() < limit, "still running after {limit:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// What the client script wrote: channels (topic -> (schema name,
/// encoding)), messages per topic in arrival order ((time, bytes)), all
/// messages in arrival order (topic), and the summary line.
struct Watched {
    channels: BTreeMap<String, (String, String)>,
    by_topic: BTreeMap<String, Vec<(u64, Vec<u8>)>>,
    order: Vec<(String, u64)>,
    decoded_generations: Vec<serde_json::Value>,
    summary: serde_json::Value,
}

fn hex(s: &str) -> Vec<u8> {
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect()
}

fn read_watched(path: &Path) -> Watched {
    let text = std::fs::read_to_string(path).expect("the client wrote its file");
    let mut w = Watched {
        channels: BTreeMap::new(),
        by_topic: BTreeMap::new(),
        order: Vec::new(),
        decoded_generations: Vec::new(),
        summary: serde_json::Value::Null,
    };
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        if let Some(c) = v["channel"].as_str() {
            let s = |k: &str| v[k].as_str().unwrap().to_string();
            w.channels.insert(c.to_string(), (s("schemaName"), s("encoding")));
        } else if let Some(t) = v["topic"].as_str() {
            let time: u64 = v["time"].as_str().unwrap().parse().unwrap();
            w.by_topic.entry(t.to_string()).or_default().push((time, hex(v["data"].as_str().unwrap())));
            w.order.push((t.to_string(), time));
            if !v["decoded"].is_null() {
                w.decoded_generations.push(v["decoded"].clone());
            }
        } else {
            w.summary = v;
        }
    }
    w
}

/// The bag's messages per topic, in the bag's order ((log time, bytes)),
/// and every message's (topic, log time) in order.
type BagMessages = (BTreeMap<String, Vec<(u64, Vec<u8>)>>, Vec<(String, u64)>);

fn bag_messages(bag: &Path) -> BagMessages {
    let reader = BagReader::open(bag).unwrap();
    let mut by_topic: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    let mut order = Vec::new();
    for m in reader.messages().unwrap() {
        let m = m.unwrap();
        by_topic.entry(m.topic.clone()).or_default().push((m.log_time, m.data.to_vec()));
        order.push((m.topic, m.log_time));
    }
    (by_topic, order)
}

fn run_client(client: &Path, url: &str, out: &Path, extra: &[&str]) -> Child {
    Command::new("node").arg(client).arg(url).arg(out).args(extra).spawn().expect("node starts")
}

fn generations_csv(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("generations.csv")).expect("the run wrote generations.csv")
}

/// The same run without a server, for its generations.csv.
fn unwatched(dir: &Path) -> Vec<u8> {
    let out = dir.join("unwatched");
    graph::run(Command::new(env!("CARGO_BIN_EXE_kilobots")).args(RUN).args(["-q", "--out", out.to_str().unwrap()]));
    generations_csv(&out)
}

#[test]
fn a_live_evolution_sends_a_foxglove_client_the_messages_of_its_bag() {
    let Some(client) = foxglove_client() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("watched");
    let mut args = RUN.to_vec();
    // Each trial's final generation, as --record final records it, at 100x real time.
    args.extend(["--out", out.to_str().unwrap(), "--foxglove", "127.0.0.1:0", "--foxglove-wait"]);
    args.extend(["--foxglove-show", "final", "--foxglove-rate", "100"]);
    let (mut run, url) = start_serving(&args);
    let received = dir.path().join("received.jsonl");
    let mut node = graph::Killed(run_client(&client, &url, &received, &[]));
    assert!(wait(&mut run, Duration::from_secs(120)).success(), "the watched run failed");
    assert!(wait(&mut node, Duration::from_secs(30)).success(), "the client failed");
    let w = read_watched(&received);
    assert_eq!(w.summary["errors"], serde_json::json!([]), "the client could not decode");
    assert!(w.summary["parameters"].as_u64().unwrap() > 20, "the run's config as parameters: {}", w.summary);
    let status = w.summary["status"].to_string();
    assert!(status.contains("showing setting N trial 1 generation 2"), "{status}");

    let (bag, _) = bag_messages(&out.join("bag"));
    for (topic, messages) in &bag {
        let ros_type = kilobot_msgs::topics::Topic::parse(topic).unwrap().ros_type();
        assert_eq!(w.channels.get(topic), Some(&(ros_type.to_string(), "cdr".to_string())), "{topic} advertised");
        // Trials run side by side, so their generations come interleaved: in time order per topic.
        let mut got = w.by_topic.get(topic).unwrap_or_else(|| panic!("nothing on {topic}")).clone();
        got.sort_by_key(|m| m.0);
        let got = &got;
        if topic == "/kilobots/arena" {
            // Latched: resent to a client that subscribes after it went out.
            assert!(!got.is_empty() && got.iter().all(|m| m == &messages[0]), "{topic}");
        } else {
            assert!(got == messages, "{topic}: {} received against {} in the bag", got.len(), messages.len());
        }
    }
    // Beyond the bag: the server's own diagnostics, after each streamed evaluation (and every second).
    let extra: Vec<&String> = w.by_topic.keys().filter(|t| !bag.contains_key(*t)).collect();
    assert_eq!(extra, ["/kilobots/diagnostics"]);
    assert!(w.by_topic["/kilobots/diagnostics"].len() >= 2);
    // Decoded by Foxglove's reader: the statistics generations.csv holds.
    assert_eq!(w.decoded_generations.len(), 6);
    assert_eq!(w.decoded_generations[5]["generation"], 2);
    assert!(generations_csv(&out) == unwatched(dir.path()), "watching changed generations.csv");
}

#[test]
fn a_port_in_use_fails_the_run_before_it_writes_anything() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_kilobots"))
        .args(RUN)
        .args(["--out", out.to_str().unwrap(), "--foxglove", &addr])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains(&format!("Foxglove server on {addr}")), "{stderr}");
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn a_bag_replayed_to_foxglove_arrives_whole_in_order_with_its_recorded_times() {
    let Some(client) = foxglove_client() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    graph::run(Command::new(env!("CARGO_BIN_EXE_kilobots")).args(RUN).args(["-q", "--out", out.to_str().unwrap()]));
    let bag = out.join("bag");
    // 120 s of recorded time at 20x; starts paused until the client plays.
    let args = ["replay", bag.to_str().unwrap(), "--foxglove", "127.0.0.1:0", "--rate", "20", "--exit-at-end"];
    let (mut replay, url) = start_serving(&args);
    let received = dir.path().join("received.jsonl");
    // Plays, pauses after 500 messages, plays again a second later.
    let mut node = graph::Killed(run_client(&client, &url, &received, &["--play", "--pause-after", "500"]));
    assert!(wait(&mut replay, Duration::from_secs(60)).success(), "the replay failed");
    assert!(wait(&mut node, Duration::from_secs(30)).success(), "the client failed");
    let w = read_watched(&received);
    assert_eq!(w.summary["errors"], serde_json::json!([]));
    let (by_topic, order) = bag_messages(&bag);
    assert!(w.order == order, "{} messages received in order against {} in the bag", w.order.len(), order.len());
    assert!(w.by_topic == by_topic, "the bytes differ");
    let end = order.iter().map(|m| m.1).max().unwrap();
    assert_eq!(w.summary["serverTime"], end.to_string(), "the server's time ends at the bag's end");
}

/// A WebSocket connection made by hand (the handshake the Foxglove
/// protocol asks for, checked), so that a test controls every byte and
/// every read.
fn connect(url: &str) -> TcpStream {
    let addr = url.trim_start_matches("ws://");
    let mut s = TcpStream::connect(addr).unwrap();
    write!(
        s,
        "GET / HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n"
    )
    .unwrap();
    let mut head = Vec::new();
    let mut byte = [0u8; 1];
    while !head.ends_with(b"\r\n\r\n") {
        s.read_exact(&mut byte).expect("the server answers the handshake");
        head.push(byte[0]);
    }
    let head = String::from_utf8_lossy(&head);
    assert!(head.starts_with("HTTP/1.1 101"), "the handshake was refused: {head}");
    s
}

/// A client frame (masked, as clients must): opcode 1 text, 2 binary.
fn frame(opcode: u8, payload: &[u8]) -> Vec<u8> {
    let mut f = vec![0x80 | opcode];
    match payload.len() {
        n if n < 126 => f.push(0x80 | n as u8),
        n if n < 65536 => {
            f.push(0x80 | 126);
            f.extend((n as u16).to_be_bytes());
        }
        n => {
            f.push(0x80 | 127);
            f.extend((n as u64).to_be_bytes());
        }
    }
    let mask = [0x12, 0x34, 0x56, 0x78];
    f.extend(mask);
    f.extend(payload.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
    f
}

/// The next frame from the server (opcode, payload); None once the
/// connection is closed or `s`'s read timeout passes.
fn read_frame(s: &mut TcpStream) -> Option<(u8, Vec<u8>)> {
    next_frame(s).ok().flatten()
}

/// The next frame from the server; Ok(None) once the connection is
/// closed, an error when `s`'s read timeout passes first.
fn next_frame(s: &mut TcpStream) -> std::io::Result<Option<(u8, Vec<u8>)>> {
    let mut h = [0u8; 2];
    match s.read_exact(&mut h) {
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
        Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => return Ok(None),
        other => other?,
    }
    Ok(frame_body(s, h))
}

/// The rest of a frame whose first two bytes are `h`.
fn frame_body(s: &mut TcpStream, h: [u8; 2]) -> Option<(u8, Vec<u8>)> {
    let len = match h[1] & 0x7f {
        126 => {
            let mut b = [0u8; 2];
            s.read_exact(&mut b).ok()?;
            u16::from_be_bytes(b) as usize
        }
        127 => {
            let mut b = [0u8; 8];
            s.read_exact(&mut b).ok()?;
            u64::from_be_bytes(b) as usize
        }
        n => n as usize,
    };
    let mut payload = vec![0u8; len];
    s.read_exact(&mut payload).ok()?;
    Some((h[0] & 0x0f, payload))
}

/// Subscribes to every channel, /ga/generation last (our runs wait for
/// its subscriber), each with its channel id as the subscription id;
/// returns how many.
fn subscribe_all(s: &mut TcpStream) -> usize {
    let channels = channel_ids(s);
    subscribe_to(s, &channels)
}

/// Subscribes to `channels` (topic -> channel id), /ga/generation last.
fn subscribe_to(s: &mut TcpStream, channels: &BTreeMap<String, u64>) -> usize {
    let mut ids: Vec<u64> = channels.iter().filter(|(t, _)| *t != "/ga/generation").map(|(_, &i)| i).collect();
    ids.extend(channels.get("/ga/generation"));
    let subs: Vec<String> = ids.iter().map(|i| format!("{{\"id\":{i},\"channelId\":{i}}}")).collect();
    let msg = format!("{{\"op\":\"subscribe\",\"subscriptions\":[{}]}}", subs.join(","));
    s.write_all(&frame(1, msg.as_bytes())).unwrap();
    ids.len()
}

/// Reads and drops whatever arrives, until the server closes; how many bytes.
fn drain(mut s: TcpStream) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let mut buf = [0u8; 65536];
        let mut total = 0;
        while let Ok(n) = s.read(&mut buf) {
            if n == 0 {
                break;
            }
            total += n as u64;
        }
        total
    })
}

#[test]
fn clients_that_never_read_or_come_ten_at_once_change_nothing_and_stop_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("watched");
    let mut args = RUN.to_vec();
    // As fast as it goes: far more than a client that never reads can hold.
    args.extend(["--out", out.to_str().unwrap(), "--foxglove", "127.0.0.1:0", "--foxglove-wait"]);
    args.extend(["--foxglove-rate", "0", "--foxglove-show", "latest"]);
    let (mut run, url) = start_serving(&args);
    // All ten connected first: the first subscription to /ga/generation starts the run.
    let mut idle = connect(&url);
    let mut readers: Vec<TcpStream> = (0..9).map(|_| connect(&url)).collect();
    let channels = channel_ids(&mut idle);
    assert_eq!(channels.len(), 26, "6 robots' 3 topics and 8 others");
    for r in &mut readers {
        channel_ids(r);
    }
    subscribe_to(&mut idle, &channels);
    let readers: Vec<_> = readers
        .into_iter()
        .map(|mut r| {
            subscribe_to(&mut r, &channels);
            drain(r)
        })
        .collect();
    assert!(wait(&mut run, Duration::from_secs(120)).success(), "the watched run failed or hung");
    for r in readers {
        assert!(r.join().unwrap() > 0, "a reading client got nothing");
    }
    drop(idle);
    assert!(generations_csv(&out) == unwatched(dir.path()), "watching changed generations.csv");
}

#[test]
fn a_hostile_client_gets_an_error_or_a_closed_connection_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("watched");
    let mut args = RUN.to_vec();
    args.extend(["--out", out.to_str().unwrap(), "--foxglove", "127.0.0.1:0", "--foxglove-wait"]);
    let (mut run, url) = start_serving(&args);
    // 1000 connections at once that never finish their handshake, held open.
    let crowd: Vec<TcpStream> =
        (0..1000).map(|_| TcpStream::connect(url.trim_start_matches("ws://")).unwrap()).collect();
    let mut terabyte = vec![0x82, 0x80 | 127];
    terabyte.extend((1u64 << 40).to_be_bytes());
    terabyte.extend([0u8; 4 + 1024]);
    // Each with the answer it must get: a status naming the error, or the connection closed.
    let hostile: Vec<(&str, Vec<u8>, &str)> = vec![
        ("bad JSON", frame(1, b"{\"op\": \"subscribe\", \"subscriptions\": ["), "status: \"Invalid message: EOF"),
        ("an unknown op", frame(1, b"{\"op\":\"launchMissiles\"}"), "status: \"Invalid message: unknown variant"),
        (
            "a subscription to no channel",
            frame(1, b"{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1,\"channelId\":999999}]}"),
            "status: \"Unknown channel ID: 999999",
        ),
        ("an unknown binary opcode", frame(2, &[0xEE, 1, 2, 3]), "status: \"Invalid message: Unknown binary opcode"),
        ("a frame claiming 1 TB", terabyte, "closed"),
    ];
    for (what, bytes, expected) in &hostile {
        let mut s = connect(&url);
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        s.write_all(bytes).unwrap();
        // A status naming the error, or the connection closed: never silence.
        let answer = loop {
            match next_frame(&mut s) {
                Err(e) => panic!("{what}: no answer within 10 s ({e})"),
                Ok(None) | Ok(Some((8, _))) => break "closed".to_string(),
                Ok(Some((1, text))) => {
                    let v: serde_json::Value = serde_json::from_slice(&text).unwrap();
                    if v["op"] == "status" {
                        break format!("status: {}", v["message"]);
                    }
                }
                Ok(Some(_)) => {}
            }
        };
        assert!(answer.starts_with(expected), "{what}: {answer}");
    }
    // The run still starts for a well-behaved subscriber and ends as it would alone.
    let mut ok = connect(&url);
    subscribe_all(&mut ok);
    let d = drain(ok);
    assert!(wait(&mut run, Duration::from_secs(120)).success(), "the run failed or hung");
    d.join().unwrap();
    drop(crowd);
    assert!(generations_csv(&out) == unwatched(dir.path()), "the hostile clients changed generations.csv");
}

#[test]
fn an_evaluation_streamed_to_foxglove_prints_what_it_prints_unwatched() {
    let lut = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/luts/hand_made_phototaxis.yaml");
    let args =
        ["evaluate", "exp1a", "--setting", "ND", "--lut", lut, "--ticks", "300", "--robots", "5", "--evaluations", "2"];
    let alone = graph::run(Command::new(env!("CARGO_BIN_EXE_kilobots")).args(args));
    let mut watched = Command::new(env!("CARGO_BIN_EXE_kilobots"));
    watched.args(args).args(["--foxglove", "127.0.0.1:0", "--foxglove-wait", "--foxglove-rate", "100"]);
    let (mut child, url) = serving(watched.stdout(Stdio::piped()));
    let mut stdout = child.0.stdout.take().unwrap();
    let mut client = connect(&url);
    assert_eq!(subscribe_all(&mut client), 5 * 3 + 8);
    let received = drain(client);
    assert!(wait(&mut child, Duration::from_secs(60)).success());
    let mut printed = Vec::new();
    stdout.read_to_end(&mut printed).unwrap();
    assert_eq!(String::from_utf8_lossy(&printed), String::from_utf8_lossy(&alone.stdout));
    // Two evaluations of 300 ticks, 23 topics: far more than the handshake and the advertisements.
    assert!(received.join().unwrap() > 100_000, "the client got the traffic");
}

#[test]
fn a_simulator_node_shows_its_ticks_in_foxglove() {
    let bin = graph::bin_dir();
    let mut node = Command::new(bin.join("kilobot_sim_node"));
    node.args(["exp1a", "--setting", "N", "--robots", "4", "--realtime", "--foxglove", "127.0.0.1:0"]);
    let (_node, url) = serving(node.stdout(Stdio::null()));
    let mut client = connect(&url);
    assert_eq!(subscribe_all(&mut client), 4 * 3 + 8);
    // Real time: a tick every 0.1 s; ten ticks of /clock, poses, lights and the robots' topics.
    client.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut binary = 0;
    while binary < 10 * (4 * 3 + 3) {
        match read_frame(&mut client) {
            // Binary frames: a message (opcode 1) or the server's time (opcode 2).
            Some((2, payload)) if payload[0] == 1 => binary += 1,
            Some(_) => {}
            None => panic!("the node stopped sending after {binary} messages"),
        }
    }
}

#[test]
fn a_client_that_stops_reading_is_disconnected_and_what_it_lost_is_counted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("watched");
    // 50 robots at 10x real time (the evaluation streams for 50 s): about
    // 1 MB/s of messages, enough to fill the sockets' buffers within
    // seconds; a backlog of 64 messages.
    let args = ["evolve", "exp1a", "--setting", "N", "--trials", "1", "--generations", "2", "--record", "none"];
    let mut args = args.to_vec();
    args.extend(["--out", out.to_str().unwrap(), "--foxglove", "127.0.0.1:0", "--foxglove-wait"]);
    args.extend(["--foxglove-rate", "10", "--foxglove-backlog", "64"]);
    let (mut run, url) = start_serving(&args);
    let mut reader = connect(&url);
    let channels = channel_ids(&mut reader);
    subscribe_to(&mut reader, &channels);
    let diagnostics = channels["/kilobots/diagnostics"];
    let mut idle = connect(&url);
    subscribe_all(&mut idle);
    // The reader keeps every /kilobots/diagnostics message.
    let seen = std::thread::spawn(move || {
        let mut rows: Vec<kilobot_msgs::Diagnostics> = Vec::new();
        while let Some((op, payload)) = read_frame(&mut reader) {
            if op == 2 && payload[0] == 1 && u32::from_le_bytes(payload[1..5].try_into().unwrap()) as u64 == diagnostics
            {
                rows.push(kilobot_msgs::cdr::decode(&payload[13..]).unwrap());
            }
        }
        rows
    });
    // The idle client reads nothing for 20 s, then finds the connection closed by the server.
    std::thread::sleep(Duration::from_secs(20));
    idle.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut buf = vec![0u8; 1 << 20];
    let closed = loop {
        match idle.read(&mut buf) {
            Ok(0) => break true,
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => break true,
            Err(_) => break false,
        }
    };
    assert!(closed, "a client that read nothing for 20 s is still served");
    // Stopped (Ctrl-C) while it streams: what it wrote is the run's.
    // SAFETY: a signal to the child this test started and still holds.
    unsafe { libc::kill(run.0.id() as i32, libc::SIGINT) };
    assert_eq!(wait(&mut run, Duration::from_secs(30)).code(), Some(130));
    let rows = seen.join().unwrap();
    let last = rows.last().expect("diagnostics every second while streaming");
    let count = |what: &str| {
        let i = last.dropped_reasons.iter().position(|r| r == what).unwrap_or_else(|| panic!("no row {what}"));
        last.dropped_counts[i]
    };
    assert_eq!(count("clients disconnected for not reading"), 1, "{last:?}");
    assert!(count("messages dropped for clients that did not keep up") > 0, "{last:?}");
}

/// Every channel the server advertises on connecting: topic -> channel id.
/// It advertises them in several messages, in no set order, all before it
/// answers a request, so the answer to a getParameters sent at once marks
/// the end of them.
fn channel_ids(s: &mut TcpStream) -> BTreeMap<String, u64> {
    s.write_all(&frame(1, br#"{"op":"getParameters","parameterNames":[],"id":"fence"}"#)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let mut ids = BTreeMap::new();
    loop {
        let (op, payload) = read_frame(s).expect("the server advertises its channels and answers");
        if op != 1 {
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&payload).unwrap();
        if v["op"] == "parameterValues" && v["id"] == "fence" {
            break;
        }
        for c in v["channels"].as_array().into_iter().flatten() {
            ids.insert(c["topic"].as_str().unwrap().to_string(), c["id"].as_u64().unwrap());
        }
    }
    s.set_read_timeout(None).unwrap();
    ids
}

/// A playbackControlRequest (binary opcode 3): play or pause, at `speed`,
/// seeking to `seek` (log time, ns) if given.
fn playback_request(play: bool, speed: f32, seek: Option<u64>, id: &str) -> Vec<u8> {
    let mut p = vec![3, if play { 0 } else { 1 }];
    p.extend(speed.to_le_bytes());
    p.push(seek.is_some() as u8);
    p.extend(seek.unwrap_or(0).to_le_bytes());
    p.extend((id.len() as u32).to_le_bytes());
    p.extend(id.as_bytes());
    frame(2, &p)
}

#[test]
fn a_replay_seeks_where_the_client_asks() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    graph::run(Command::new(env!("CARGO_BIN_EXE_kilobots")).args(RUN).args(["-q", "--out", out.to_str().unwrap()]));
    let bag = out.join("bag");
    let (_, order) = bag_messages(&bag);
    // The second trial's final generation: its last 20 s of recorded time.
    let end = order.iter().map(|m| m.1).max().unwrap();
    let seek = end - 20_000_000_000;
    let expected = order.iter().filter(|m| m.1 >= seek).count();
    let args = ["replay", bag.to_str().unwrap(), "--foxglove", "127.0.0.1:0", "--rate", "20", "--exit-at-end"];
    let (mut replay, url) = start_serving(&args);
    let mut client = connect(&url);
    subscribe_all(&mut client);
    // Paused at the start: seek, then play.
    client.write_all(&playback_request(false, 1.0, Some(seek), "seek")).unwrap();
    client.write_all(&playback_request(true, 1.0, None, "play")).unwrap();
    let mut times = Vec::new();
    while let Some((op, payload)) = read_frame(&mut client) {
        if op == 2 && payload[0] == 1 {
            times.push(u64::from_le_bytes(payload[5..13].try_into().unwrap()));
        }
    }
    assert!(wait(&mut replay, Duration::from_secs(60)).success());
    assert!(times.iter().all(|&t| t >= seek), "a message from before the seek");
    assert_eq!(times.len(), expected, "every message from the seek on, once");
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "in order");
}
