//! Every decoder of bytes that come from outside the program, behind one
//! function of arbitrary bytes each ([`TARGETS`]): what `fuzz/` runs under
//! libFuzzer (`benches/fuzz.sh`) and what `tests/fuzz_corpus.rs` replays
//! from the committed seeds, corpus and regressions on every test run.
//!
//! A target returns for any input, whatever it is: a decoded value or the
//! decoder's error. A panic, a hang or an allocation the input does not
//! justify is a bug the fuzzer reports. Where a decoder's output can be
//! encoded again, the target also checks that it round-trips.

use kilobot_msgs as w;
use kilobot_msgs::WireType;
use kilobot_msgs::cdr::{decode, encode};
use std::path::Path;

/// A decoder of arbitrary bytes.
pub type Decode = fn(&[u8]);

/// Each target by name (the name of its folder under `fuzz/corpus/` and
/// of its binary under `fuzz/fuzz_targets/`).
pub const TARGETS: &[(&str, Decode)] = &[
    ("cdr", cdr),
    ("rtps", rtps),
    ("foxglove", foxglove),
    ("bag", bag),
    ("config", config),
    ("lut", lut),
    ("scenario", scenario),
];

/// Decodes `data` as CDR of `T`; what decodes must encode, and decode and
/// encode again to the same bytes.
fn round_trip<T: WireType>(data: &[u8]) {
    let Ok(msg) = decode::<T>(data) else { return };
    let once = encode(&msg).unwrap_or_else(|e| panic!("{}: a decoded message does not encode: {e}", T::ROS_TYPE));
    let again =
        decode::<T>(&once).unwrap_or_else(|e| panic!("{}: an encoded message does not decode: {e}", T::ROS_TYPE));
    let twice = encode(&again).expect("it encoded once");
    assert!(once == twice, "{}: encoding is not stable across a round trip", T::ROS_TYPE);
}

/// Every wire type a peer can send us or a bag can hold: the messages of
/// our topics, the standard ones they are built of, and our services'
/// requests and replies. [`cdr`] picks one by an input's first byte.
pub const WIRE_TYPES: &[(&str, Decode)] = &[
    (w::Time::ROS_TYPE, round_trip::<w::Time>),
    (w::Duration::ROS_TYPE, round_trip::<w::Duration>),
    (w::Clock::ROS_TYPE, round_trip::<w::Clock>),
    (w::Header::ROS_TYPE, round_trip::<w::Header>),
    (w::Point::ROS_TYPE, round_trip::<w::Point>),
    (w::Vector3::ROS_TYPE, round_trip::<w::Vector3>),
    (w::Quaternion::ROS_TYPE, round_trip::<w::Quaternion>),
    (w::Pose::ROS_TYPE, round_trip::<w::Pose>),
    (w::PoseArray::ROS_TYPE, round_trip::<w::PoseArray>),
    (w::ColorRGBA::ROS_TYPE, round_trip::<w::ColorRGBA>),
    (w::CompressedImage::ROS_TYPE, round_trip::<w::CompressedImage>),
    (w::UVCoordinate::ROS_TYPE, round_trip::<w::UVCoordinate>),
    (w::MeshFile::ROS_TYPE, round_trip::<w::MeshFile>),
    (w::Marker::ROS_TYPE, round_trip::<w::Marker>),
    (w::MarkerArray::ROS_TYPE, round_trip::<w::MarkerArray>),
    (w::LightReading::ROS_TYPE, round_trip::<w::LightReading>),
    (w::Neighbours::ROS_TYPE, round_trip::<w::Neighbours>),
    (w::MotorCommand::ROS_TYPE, round_trip::<w::MotorCommand>),
    (w::SwarmReadings::ROS_TYPE, round_trip::<w::SwarmReadings>),
    (w::SwarmCommands::ROS_TYPE, round_trip::<w::SwarmCommands>),
    (w::GenerationStats::ROS_TYPE, round_trip::<w::GenerationStats>),
    (w::Diagnostics::ROS_TYPE, round_trip::<w::Diagnostics>),
    (w::Worker::ROS_TYPE, round_trip::<w::Worker>),
    (w::Lights::ROS_TYPE, round_trip::<w::Lights>),
    (w::Population::ROS_TYPE, round_trip::<w::Population>),
    (w::SetLutRequest::ROS_TYPE, round_trip::<w::SetLutRequest>),
    (w::SetLutResponse::ROS_TYPE, round_trip::<w::SetLutResponse>),
    (w::ResetRequest::ROS_TYPE, round_trip::<w::ResetRequest>),
    (w::ResetResponse::ROS_TYPE, round_trip::<w::ResetResponse>),
    (w::EvaluateRequest::ROS_TYPE, round_trip::<w::EvaluateRequest>),
    (w::EvaluateResponse::ROS_TYPE, round_trip::<w::EvaluateResponse>),
];

/// CDR (with its 4-byte header, either byte order) of the wire type the
/// first byte picks from [`WIRE_TYPES`].
pub fn cdr(data: &[u8]) {
    let Some((&which, message)) = data.split_first() else { return };
    (WIRE_TYPES[which as usize % WIRE_TYPES.len()].1)(message)
}

/// A datagram from the network as rustdds parses it: an RTPS message
/// (header and submessages, as merged datagrams carry them), or, where
/// the first byte's top bit is set, discovery data (an SPDP participant,
/// an SEDP reader, writer or topic: the first byte's low two bits; its
/// bit 2, little-endian) in PL_CDR.
pub fn rtps(data: &[u8]) {
    let Some((&first, rest)) = data.split_first() else { return };
    match first & 0x80 != 0 {
        true => {
            rustdds::fuzzing::discovery_data(first & 3, first & 4 != 0, rest);
        }
        false => {
            let _ = rustdds::fuzzing::rtps_message(rest);
        }
    }
}

/// A frame a Foxglove client sends our live server (`--foxglove` of
/// `kilobots evolve` and `replay`, the simulator node's), parsed as the
/// Foxglove SDK's WebSocket server parses it (protocol v1): the first
/// byte's low bit says a text frame
/// (JSON: subscribe, advertise, parameters, playback...) or a binary one
/// (message data, service calls, playback control).
pub fn foxglove(data: &[u8]) {
    use foxglove::protocol::v1::client::ClientMessage;
    let Some((&first, frame)) = data.split_first() else { return };
    match first & 1 {
        0 => {
            let Ok(text) = std::str::from_utf8(frame) else { return };
            let _ = ClientMessage::parse_json(text);
        }
        _ => {
            let _ = ClientMessage::parse_binary(frame);
        }
    }
}

/// An MCAP file as `kilobots inspect`, `inspect --recover` and `replay`
/// read it: the checked summary, the records a cut-short file still
/// holds, and every message in file order, each decoded by its topic's
/// type where that is one of ours.
pub fn bag(data: &[u8]) {
    let name = Path::new("fuzzed.mcap");
    let _ = kilobot_bag::inspect_bytes(name, data);
    let _ = kilobot_bag::recover_bytes(name, data);
    let reader = kilobot_bag::BagReader::from_bytes(name.to_path_buf(), data.to_vec());
    let Ok(messages) = reader.messages() else { return };
    for m in messages {
        let Ok(m) = m else { break };
        if let Some(t) = kilobot_msgs::topics::Topic::parse(&m.topic) {
            let ros_type = t.ros_type();
            if let Some(&(_, decode)) = WIRE_TYPES.iter().find(|(name, _)| *name == ros_type) {
                decode(&m.data);
            }
        }
    }
}

/// The most robots a fuzzed config may ask for before its simulation is
/// built and stepped (a valid config may ask for many more; building
/// those only measures the machine's memory).
const MAX_ROBOTS_SIMULATED: usize = 64;

/// An experiment config file (YAML), as `kilobots evolve FILE` reads it:
/// parsed and validated; a valid one written back reads back the same,
/// and its world (small enough) is built and stepped a few ticks.
pub fn config(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(cfg) = kilobot_evolve::ExperimentConfig::from_yaml(text, "fuzzed") else { return };
    let yaml = cfg.to_yaml();
    let again = kilobot_evolve::ExperimentConfig::from_yaml(&yaml, "written back")
        .unwrap_or_else(|e| panic!("a valid config written back does not read: {e}\n{yaml}"));
    assert_eq!(again.to_yaml(), yaml, "a config written back reads back otherwise");
    if cfg.sim.robots.count <= MAX_ROBOTS_SIMULATED
        && let Some(setting) = cfg.settings.first()
        && let Ok(sim) = cfg.simulation(setting)
    {
        drive_forward(sim, cfg.seed, 5);
    }
}

/// Places `sim`'s robots from `trial_seed` and runs `ticks` ticks, every
/// robot driving forward (a placement that fails ends it).
fn drive_forward(mut sim: kilobot_sim::Simulation, trial_seed: u64, ticks: usize) {
    if sim.reset(kilobot_sim::EvaluationSeed { trial_seed, index: 0 }).is_err() {
        return;
    }
    let forward = vec![kilobot_controller::MotorCommand { left: 1.0, right: 1.0 }; sim.robot_count()];
    for _ in 0..ticks {
        sim.step(&forward);
    }
}

/// A LUT file (YAML or JSON: rows, genes, a bare list or a population),
/// as `--lut` reads it.
pub fn lut(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = kilobot_evolve::lutfile::parse(text, "fuzzed");
}

/// A light scenario (YAML), as the simulator's reset service reads it
/// from a request: parsed, set on a small world and run a few ticks.
pub fn scenario(data: &[u8]) {
    /// exp1a with 5 robots and 20 ticks, resolved once for every input.
    static SMALL: std::sync::OnceLock<kilobot_evolve::ExperimentConfig> = std::sync::OnceLock::new();
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(scenario) = serde_yaml::from_str::<kilobot_sim::Scenario>(text) else { return };
    let cfg = SMALL.get_or_init(|| {
        let overrides = kilobot_evolve::Overrides {
            sim: kilobot_evolve::SimOverrides { robots: Some(5), ticks: Some(20), ..Default::default() },
            ..Default::default()
        };
        kilobot_evolve::ExperimentConfig::resolve("exp1a", &overrides).expect("the exp1a preset resolves")
    });
    let Ok(mut sim) = cfg.simulation(&cfg.settings[0]) else { return };
    if sim.set_scenario(scenario).is_ok() {
        drive_forward(sim, 1, 20);
    }
}

/// The seeds of each target's corpus, made from real inputs: every wire
/// type (empty and filled), a small bag whole and cut short, the presets'
/// configs and scenarios, the example LUT files. The `seeds` example
/// writes them into `fuzz/seeds/<target>/`, where the fuzzer starts.
pub fn seeds(target: &str) -> Vec<(String, Vec<u8>)> {
    match target {
        "cdr" => cdr_seeds(),
        "rtps" => rtps_seeds(),
        "foxglove" => foxglove_seeds(),
        "bag" => bag_seeds(),
        "config" => kilobot_evolve::experiment::PRESETS
            .iter()
            .map(|(name, text)| (format!("preset-{name}"), text.as_bytes().to_vec()))
            .collect(),
        "lut" => LUT_FILES.iter().map(|(name, text)| (format!("lut-{name}"), text.as_bytes().to_vec())).collect(),
        "scenario" => kilobot_evolve::experiment::preset_names()
            .into_iter()
            .map(|name| {
                let cfg = kilobot_evolve::ExperimentConfig::load(name).expect("every preset loads");
                let yaml = serde_yaml::to_string(&cfg.sim.scenario).expect("a scenario serialises");
                (format!("scenario-{name}"), yaml.into_bytes())
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// The example LUT files, and a population as `populations/*.json` holds it.
const LUT_FILES: &[(&str, &str)] = &[
    ("hand_made_phototaxis", include_str!("../../../examples/luts/hand_made_phototaxis.yaml")),
    ("hand_made_kilobot_phototaxis", include_str!("../../../examples/luts/hand_made_kilobot_phototaxis.yaml")),
    ("paper_table1", include_str!("../../../examples/luts/paper_table1.yaml")),
    ("exp1a_kilobot_evolved", include_str!("../../../examples/luts/exp1a_kilobot_evolved.yaml")),
    (
        "population",
        r#"{"final_population": [{"genes": [0.1, 0.9, 0.5, 0.5, 1.0, 0.0, 0.3, 0.7, 0.2, 0.2, 0.9, 0.1, 0.4, 0.6, 0.8, 0.8, 0.0, 1.0, 0.5, 0.25], "fitness": 1234.5}]}"#,
    ),
];

fn seed<T: WireType>(name: &str, msg: &T) -> (String, Vec<u8>) {
    let which = WIRE_TYPES.iter().position(|(n, _)| *n == T::ROS_TYPE).expect("every seed's type is in WIRE_TYPES");
    let mut data = vec![which as u8];
    data.extend(encode(msg).expect("a seed encodes"));
    (format!("{}-{name}", T::ROS_TYPE.replace('/', "_")), data)
}

fn cdr_seeds() -> Vec<(String, Vec<u8>)> {
    let genes: Vec<f64> = (0..20).map(|i| i as f64 / 19.0).collect();
    let point = w::Point { x: 0.25, y: -0.5, z: 0.0 };
    let pose = w::Pose { position: point.clone(), orientation: w::Quaternion { x: 0.0, y: 0.0, z: 0.38, w: 0.92 } };
    let header = w::Header { stamp: w::Time { sec: 12, nanosec: 500_000_000 }, frame_id: "arena".into() };
    vec![
        seed("empty", &w::Time::default()),
        seed("empty", &w::Clock::default()),
        seed("empty", &w::Header::default()),
        seed("empty", &w::Pose::default()),
        seed("two", &w::PoseArray { header: header.clone(), poses: vec![pose.clone(), pose] }),
        seed("empty", &w::Marker::default()),
        seed("empty", &w::MarkerArray::default()),
        seed("empty", &w::CompressedImage::default()),
        seed("some", &w::LightReading { tick: 42, light: 0.61 }),
        seed("three", &w::Neighbours { tick: 42, distances_mm: vec![33.0, 47.5, 80.0] }),
        seed("some", &w::MotorCommand { tick: 42, left: 1.0, right: 0.25 }),
        seed(
            "two",
            &w::SwarmReadings {
                tick: 7,
                light: vec![0.3, 0.8],
                neighbour_counts: vec![1, 0],
                distances_mm: vec![52.0],
            },
        ),
        seed("two", &w::SwarmCommands { tick: 7, robots: vec![0, 1], left: vec![1.0, 0.0], right: vec![0.5, 1.0] }),
        seed("some", &w::GenerationStats { setting: "N".into(), trial: 1, generation: 3, ..Default::default() }),
        seed(
            "one",
            &w::Diagnostics {
                tick: 9,
                dropped_topics: vec!["/kilobot_3/motor_cmd".into()],
                dropped_reasons: vec!["late".into()],
                dropped_counts: vec![2],
            },
        ),
        seed(
            "some",
            &w::Worker { namespace: "/w1".into(), fingerprint: "abc".into(), robots: 50, evaluations: 3, busy: true },
        ),
        seed("one", &w::Lights { tick: 1, positions: vec![point], on: vec![true] }),
        seed("empty", &w::Population::default()),
        seed("some", &w::SetLutRequest { genes: genes.clone() }),
        seed("some", &w::SetLutResponse { success: false, message: "genes must be in [0, 1]".into() }),
        seed("empty", &w::ResetRequest::default()),
        seed("empty", &w::ResetResponse::default()),
        seed("empty", &w::EvaluateRequest::default()),
        seed("empty", &w::EvaluateResponse::default()),
    ]
}

/// An RTPS message (RTPS 2.5, 8.3.3): the 20-byte header and `submessages`.
fn rtps_message(submessages: &[&[u8]]) -> Vec<u8> {
    let mut m = vec![0];
    m.extend(b"RTPS\x02\x05\x01\x12");
    m.extend([7u8; 12]);
    submessages.iter().for_each(|s| m.extend(*s));
    m
}

fn rtps_seeds() -> Vec<(String, Vec<u8>)> {
    // Submessages: id, flags (bit 0: little-endian), 2-byte length, body.
    let info_ts: &[u8] = &[0x09, 0x01, 8, 0, 1, 0, 0, 0, 0, 0, 0, 0];
    let info_dst: &[u8] = &[0x0e, 0x01, 12, 0, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9];
    let heartbeat: &[u8] =
        &[0x07, 0x01, 28, 0, 0, 0, 0, 0, 0, 0, 1, 2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 5, 0, 0, 0, 1, 0, 0, 0];
    let acknack: &[u8] = &[0x06, 0x01, 24, 0, 0, 0, 1, 7, 0, 0, 1, 2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0];
    // DATA: extra flags, octets to inline QoS, reader and writer ids, sequence number, then a CDR payload.
    let data: &[u8] = &[
        0x15, 0x05, 28, 0, 0, 0, 16, 0, 0, 0, 0, 0, 0, 0, 1, 2, 0, 0, 0, 0, 3, 0, 0, 0, 0, 1, 0, 0, 42, 0, 0, 0, 0, 0,
        0, 0,
    ];
    // PL_CDR: PID_PARTICIPANT_GUID (0x50, 16 bytes), then PID_SENTINEL.
    let mut participant = vec![0x80 | 4, 0x50, 0, 16, 0];
    participant.extend([7u8; 12]);
    participant.extend([0, 0, 1, 0xc1, 1, 0, 0, 0]);
    vec![
        ("rtps-info-ts".into(), rtps_message(&[info_ts])),
        ("rtps-merged".into(), rtps_message(&[info_ts, data, heartbeat, info_dst, info_ts, data])),
        ("rtps-acknack".into(), rtps_message(&[info_dst, acknack])),
        ("discovery-participant".into(), participant),
    ]
}

/// What Foxglove and Lichtblick send a server: text frames (first byte
/// 0) and binary ones (first byte 1).
fn foxglove_seeds() -> Vec<(String, Vec<u8>)> {
    let text = |name: &str, json: &str| (format!("text-{name}"), [&[0u8][..], json.as_bytes()].concat());
    let mut seeds = vec![
        text("subscribe", r#"{"op":"subscribe","subscriptions":[{"id":1,"channelId":3}]}"#),
        text("unsubscribe", r#"{"op":"unsubscribe","subscriptionIds":[1]}"#),
        text(
            "advertise",
            &format!(
                r#"{{"op":"advertise","channels":[{{"id":2,"topic":"/cmd","encoding":"cdr","schemaName":"{}"}}]}}"#,
                w::MotorCommand::ROS_TYPE
            ),
        ),
        text("get-parameters", r#"{"op":"getParameters","parameterNames":["robots"],"id":"a"}"#),
        text("set-parameters", r#"{"op":"setParameters","parameters":[{"name":"robots","value":3}],"id":"b"}"#),
        text("subscribe-parameter-updates", r#"{"op":"subscribeParameterUpdates","parameterNames":["robots"]}"#),
        text("fetch-asset", r#"{"op":"fetchAsset","uri":"package://kilobots/arena.stl","requestId":7}"#),
    ];
    // Binary: opcode 1 (message data: channel id, then the message), 2 (a service call).
    let mut data = vec![1u8, 1];
    data.extend(2u32.to_le_bytes());
    data.extend(encode(&w::MotorCommand { tick: 1, left: 1.0, right: 0.0 }).expect("a seed encodes"));
    seeds.push(("binary-message-data".into(), data));
    let mut call = vec![1u8, 2];
    call.extend(5u32.to_le_bytes());
    call.extend(9u32.to_le_bytes());
    call.extend(3u32.to_le_bytes());
    call.extend(b"cdr");
    call.extend([0, 1, 0, 0]);
    seeds.push(("binary-service-call".into(), call));
    seeds
}

fn bag_seeds() -> Vec<(String, Vec<u8>)> {
    use kilobot_msgs::topics::{RobotTopic, Topic};
    let dir = tempfile::tempdir().expect("a temporary folder");
    let mut bag = kilobot_bag::Bag::create(dir.path(), "seed: 1\n", 8).expect("a bag in a temporary folder");
    for tick in 0..40u64 {
        let t = tick * 100_000_000;
        bag.write(&Topic::Clock.name(), t, &w::Clock { clock: w::Time { sec: 0, nanosec: t as u32 } }).unwrap();
        for i in 0..3 {
            let light = w::LightReading { tick, light: 0.1 * i as f64 };
            bag.write(&Topic::Robot(i, RobotTopic::Light).name(), t, &light).unwrap();
            let near = w::Neighbours { tick, distances_mm: vec![40.0 + i as f64] };
            bag.write(&Topic::Robot(i, RobotTopic::Neighbours).name(), t, &near).unwrap();
        }
    }
    bag.finish().expect("the bag closes");
    let whole = std::fs::read(dir.path().join("bag_0.mcap")).expect("the bag was written");
    let half = whole[..whole.len() / 2].to_vec();
    vec![("bag-whole".into(), whole), ("bag-cut-short".into(), half)]
}
