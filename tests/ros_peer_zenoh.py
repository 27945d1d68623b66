"""Nodes on rmw_zenoh as they would see and serve ours, played by a Zenoh
peer (PyPI `eclipse-zenoh`) that speaks rmw_zenoh's layout as its design
documents it, not through our code: topics and services on the key
expressions `<domain>/<name>/<DDS type>/<RIHS01 hash>`, the graph in
liveliness tokens (`@ros2_lv/<domain>/<zid>/<node id>/<entity id>/<kind>/
<enclave>/<namespace>/<node>/<name>/<type>/<hash>/<qos>`, a `/` in a name
written `%`; kinds NN node, MP publisher, MS subscription, SS server, SC
client), payloads XCDR1 little-endian, and with every sample, request and
reply an attachment (sequence number, source timestamp, 16-byte GID:
zenoh-ext serialized). Used by tests/zenoh_graph.rs. Loopback only, no
scouting; ROS_DOMAIN_ID as rmw_zenoh reads it.

    python3 ros_peer_zenoh.py serve ENDPOINT SECONDS ROBOTS EVALUATIONS FINGERPRINT HASHES

A simulator and LUT controllers as nodes on rmw_zenoh would serve them:
listens on ENDPOINT (`tcp/127.0.0.1:PORT`) and serves
/kilobot_<i>/set_lut for robots 0..ROBOTS-1, /kilobots/reset and
/kilobots/evaluate as complete queryables (rmw_zenoh's clients query only
those), announced by SS tokens; each reply's attachment echoes
its request's sequence number and GID. It announces itself as a
simulator worker of the run's configuration FINGERPRINT on
/kilobots/workers (kilobot_msgs/msg/Worker, every 0.2 s), as our
simulator does. HASHES: `SetLut=RIHS01_...,Reset=...,Evaluate=...,
Worker=...`, each type's hash (what rosidl would compile into a C++ node). Each evaluation
is answered with every robot's fitness taken from the LUT last loaded
into it (the sum of its genes, a value the test can recompute) and prints
one JSON line: {"fitness": [...], "mean_light_distance_m": ...}. Exits
after EVALUATIONS evaluations (0), on a request or attachment it cannot
read (2, naming it), or after SECONDS (1).

    python3 ros_peer_zenoh.py drive ENDPOINT SECONDS ROBOTS HASHES

A controller node of the user's own on rmw_zenoh, driving the robots
ROBOTS (e.g. `3,7`) with kilobot_rule_controller's rule (bright and
someone within 50 mm: stop; bright: (0.3, 0.1); dark: (1.0, 0.9)):
listens on ENDPOINT, subscribes to each robot's `light` and `neighbours`
and publishes its `motor_cmd` (the topics' QoS: reliable, volatile,
keep-last 16), announced by NN, MS and MP tokens; answers a tick once
both readings of it are in. HASHES:
`LightReading=RIHS01_...,Neighbours=...,MotorCommand=...`. Runs until
stopped or SECONDS have passed; exits 2 on a sample it cannot read.

    python3 ros_peer_zenoh.py hostile ENDPOINT SECONDS HASHES

A hostile peer: listens on ENDPOINT and, every 5 ms until stopped or
SECONDS have passed, puts samples that are not CDR (one byte, 0xff) on
/kilobot_0/motor_cmd and /kilobot_0/light, keyed and announced (MP
tokens) with the topics' types and HASHES (`LightReading=RIHS01_...,
MotorCommand=...`), every other one without rmw_zenoh's attachment.
Prints `sent N` after every 100 samples.

    python3 ros_peer_zenoh.py late ENDPOINT SECONDS TOPIC TYPE HASH

A subscription on rmw_zenoh that joins late to a latched topic (QoS
reliable, transient local, keep-last 1), made as rmw_zenoh makes one: a
zenoh-ext advanced subscriber that detects publishers and queries their
caches for their last sample (late publishers too) and recovers missed
ones from heartbeats, announced by an MS token with that QoS. TOPIC
(e.g. /kilobots/arena) of our TYPE (`package/msg/Name`) and its HASH,
through the router at ENDPOINT. Prints one JSON line, {"payload": HEX, "seq": N, "gid": HEX}, for the
first sample, and exits; exits 1 after SECONDS.

    python3 ros_peer_zenoh.py latch ENDPOINT SECONDS TOPIC TYPE HASH PAYLOAD

A latched publisher on rmw_zenoh: an advanced publisher that caches its
last sample, can be detected and sends sporadic heartbeats (every
0.5 s), as rmw_zenoh makes a reliable transient-local one, announced by
an MP token with that QoS, listening on ENDPOINT. Puts PAYLOAD (hex CDR) once on TOPIC, prints
{"ready": true}, and stays for SECONDS.

    python3 ros_peer_zenoh.py watch ENDPOINT SECONDS SAMPLES

`ros2 node list`, `ros2 topic list -t` and `ros2 topic echo /clock` on
rmw_zenoh: connects to the router at ENDPOINT, reads the graph until the
simulator's node and its /clock publisher are in it, subscribes to /clock
on the publisher's key (announcing an MS token, as a subscription does,
so the simulator sees a reader), prints {"ready": true}, then, after
SAMPLES samples, one JSON line: the nodes, every publisher's and
server's (type, hash), and each sample's time and attachment. Exits 1
after SECONDS.
"""

import json
import os
import queue
import struct
import sys
import time

import zenoh
import zenoh.ext
from zenoh.ext import Int64, z_deserialize, z_serialize

# What the evaluations answer besides fitness, for the test to find in
# generations.csv.
MEAN_LIGHT_DISTANCE_M = 0.125
# CDR_LE encapsulation (XCDR1, little-endian), the header of every payload.
CDR_LE = b"\x00\x01\x00\x00"
# rmw_zenoh's QoS field for a service: the default profile, keep-last 10.
SERVICE_QOS = "::,10:,:,:,,"


class CdrReader:
    """Reads XCDR1 little-endian fields; alignment counts from after the
    4-byte encapsulation header."""

    def __init__(self, data):
        if data[:4] != CDR_LE:
            raise ValueError(f"encapsulation {data[:4].hex()}, not CDR_LE")
        self.data, self.pos = data[4:], 0

    def _take(self, fmt, size):
        self.pos += -self.pos % size
        (v,) = struct.unpack_from("<" + fmt, self.data, self.pos)
        self.pos += size
        return v

    def i32(self):
        return self._take("i", 4)

    def u32(self):
        return self._take("I", 4)

    def u64(self):
        return self._take("Q", 8)

    def f64(self):
        return self._take("d", 8)

    def string(self):
        n = self.u32()
        raw = self.data[self.pos : self.pos + n]
        if n == 0 or len(raw) != n or raw[-1] != 0:
            raise ValueError(f"a string of {n} bytes without its NUL")
        self.pos += n
        return raw[:-1].decode()

    def f64_seq(self):
        return [self.f64() for _ in range(self.u32())]

    def end(self):
        if self.data[self.pos :].strip(b"\x00"):
            raise ValueError(f"{len(self.data) - self.pos} bytes left over")


class CdrWriter:
    """Writes XCDR1 little-endian fields (alignment as CdrReader's)."""

    def __init__(self):
        self.data = bytearray()

    def _put(self, fmt, size, v):
        self.data += b"\x00" * (-len(self.data) % size)
        self.data += struct.pack("<" + fmt, v)
        return self

    def boolean(self, v):
        return self._put("?", 1, v)

    def u32(self, v):
        return self._put("I", 4, v)

    def u64(self, v):
        return self._put("Q", 8, v)

    def f64(self, v):
        return self._put("d", 8, v)

    def string(self, s):
        raw = s.encode() + b"\x00"
        self.u32(len(raw))
        self.data += raw
        return self

    def seq(self, put, values):
        self.u32(len(values))
        for v in values:
            put(v)
        return self

    def bytes(self):
        return CDR_LE + bytes(self.data)


def read_attachment(attachment):
    """(sequence number, timestamp, GID) of a sample's or request's attachment, as
    rmw_zenoh writes it: i64, i64, then the 16-byte GID as a sequence
    (zenoh-ext: a one-byte length, 16, then the bytes)."""
    if attachment is None:
        raise ValueError("no attachment")
    raw = attachment.to_bytes()
    if len(raw) != 33 or raw[16] != 16:
        raise ValueError(f"an attachment of {len(raw)} bytes ({raw.hex()}), not rmw_zenoh's 33")
    seq, stamp, gid = z_deserialize(tuple[Int64, Int64, bytes], attachment)
    return int(seq), int(stamp), bytes(gid)


def attachment(seq, gid):
    """A sample's or reply's attachment: a sequence number and a GID (a
    reply's: its request's), with the time now."""
    return z_serialize((Int64(seq), Int64(time.time_ns()), gid))


def mangle(name):
    return name.replace("/", "%")


def open_zenoh_session(listen, connect):
    """A peer zenoh_session as rmw_zenoh opens one, on loopback only."""
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("listen/endpoints", json.dumps(listen))
    config.insert_json5("connect/endpoints", json.dumps(connect))
    config.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(config)


def serve(endpoint, seconds, robots, evaluations, fingerprint, hashes):
    hashes = dict(kv.split("=", 1) for kv in hashes.split(","))
    domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    deadline = time.time() + seconds
    zenoh_session = open_zenoh_session([endpoint], [])
    zid = str(zenoh_session.info.zid())
    node, node_id = "kilobot_peer", 0
    tokens = [zenoh_session.liveliness().declare_token(f"@ros2_lv/{domain}/{zid}/{node_id}/{node_id}/NN/%/%/{node}")]
    requests = queue.Queue()
    queryables = []

    def server(service, srv_type, entity_id):
        dds_type = f"kilobot_msgs::srv::dds_::{srv_type}_"
        key = f"{domain}/{service.lstrip('/')}/{dds_type}/{hashes[srv_type]}"
        # Complete, as rmw_zenoh's: its clients query only complete queryables.
        queryables.append(zenoh_session.declare_queryable(key, lambda q: requests.put((service, srv_type, q)), complete=True))
        tokens.append(
            zenoh_session.liveliness().declare_token(
                f"@ros2_lv/{domain}/{zid}/{node_id}/{entity_id}/SS/%/%/{node}/"
                f"{mangle(service)}/{dds_type}/{hashes[srv_type]}/{SERVICE_QOS}"
            )
        )

    for i in range(robots):
        server(f"/kilobot_{i}/set_lut", "SetLut", 10 + i)
    server("/kilobots/reset", "Reset", 1)
    server("/kilobots/evaluate", "Evaluate", 2)

    # The worker announcement: namespace "/" (the simulator's services at
    # the root), this run's fingerprint, the robots, evaluations done, busy.
    worker_type = "kilobot_msgs::msg::dds_::Worker_"
    workers = zenoh_session.declare_publisher(f"{domain}/kilobots/workers/{worker_type}/{hashes['Worker']}")
    tokens.append(
        zenoh_session.liveliness().declare_token(
            f"@ros2_lv/{domain}/{zid}/{node_id}/3/MP/%/%/{node}/%kilobots%workers/"
            f"{worker_type}/{hashes['Worker']}/::,10:,:,:,,"
        )
    )
    worker_gid, announced, next_announcement = os.urandom(16), 0, 0.0

    luts, answered, last_seq = {}, {}, {}
    while len(answered) < evaluations:
        if time.time() >= next_announcement:
            announced += 1
            w = CdrWriter().string("/").string(fingerprint).u32(robots).u64(len(answered)).boolean(False)
            workers.put(w.bytes(), attachment=attachment(announced, worker_gid))
            next_announcement = time.time() + 0.2
        left = deadline - time.time()
        if left <= 0:
            print(f"{len(answered)} of {evaluations} evaluations in {seconds} s", file=sys.stderr)
            sys.exit(1)
        try:
            service, srv_type, query = requests.get(timeout=min(left, 0.2))
        except queue.Empty:
            continue
        try:
            seq, _, gid = read_attachment(query.attachment)
            # Each client numbers its requests upwards.
            if seq <= last_seq.get(gid, -1):
                raise ValueError(f"sequence number {seq} after {last_seq[gid]}")
            last_seq[gid] = seq
            r = CdrReader(query.payload.to_bytes())
            w = CdrWriter()
            if srv_type == "SetLut":
                genes = r.f64_seq()
                r.end()
                ok = len(genes) == 20
                if ok:
                    luts[int(service.split("/")[1].split("_")[1])] = genes
                w.boolean(ok).string("" if ok else f"{len(genes)} genes, not 20")
            elif srv_type == "Reset":
                r.u64(), r.u64(), r.string()
                r.end()
                w.boolean(True).string("")
            else:
                r.u64(), r.u64(), r.string()
                call_id = r.u64()
                r.end()
                # A resent request (the same call id) gets the first answer.
                if call_id not in answered:
                    fitness = [sum(luts.get(i, [])) for i in range(robots)]
                    answered[call_id] = fitness
                    print(json.dumps({"fitness": fitness, "mean_light_distance_m": MEAN_LIGHT_DISTANCE_M}), flush=True)
                fitness = answered[call_id]
                w.boolean(True).string("").seq(w.f64, fitness).f64(MEAN_LIGHT_DISTANCE_M).f64(0.0).u32(1).f64(1.0)
                w.seq(w.u32, []).u64(0).seq(w.string, []).seq(w.string, []).seq(w.u64, [])
        except (ValueError, struct.error) as e:
            print(f"{service}: {e}", file=sys.stderr)
            sys.exit(2)
        query.reply(query.key_expr, w.bytes(), attachment=attachment(seq, gid))
        query.drop()
    # Replies still in flight reach the GA before this peer goes.
    time.sleep(1)
    zenoh_session.close()


def rule(light, distances_mm):
    """kilobot_rule_controller's rule, (left, right) from one tick's readings."""
    if light > 0.7:
        return (0.0, 0.0) if any(d < 50.0 for d in distances_mm) else (0.3, 0.1)
    return (1.0, 0.9)


class TopicNode:
    """A node on rmw_zenoh with topics of our types: a peer Zenoh session
    listening on ENDPOINT (or connecting to a router there), the node's NN token, and for each topic its
    key expression and its MP or MS token (the topics' QoS: reliable,
    volatile, keep-last 16). HASHES: `Type=RIHS01_...,...`."""

    QOS = "::,16:,:,:,,"
    # Reliable, transient local, keep-last 1: a latched topic.
    LATCHED = ":1:,1:,:,:,,"

    def __init__(self, endpoint, seconds, hashes, name, listen=True):
        self.hashes = dict(kv.split("=", 1) for kv in hashes.split(","))
        self.domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
        self.deadline = time.time() + seconds
        if listen:
            self.zenoh_session = open_zenoh_session([endpoint], [])
        else:
            self.zenoh_session = open_zenoh_session(["tcp/127.0.0.1:0"], [endpoint])
        self.zid = str(self.zenoh_session.info.zid())
        self.name = name
        self.tokens = [self.token(f"0/0/NN/%/%/{name}")]

    def token(self, rest):
        return self.zenoh_session.liveliness().declare_token(f"@ros2_lv/{self.domain}/{self.zid}/{rest}")

    def key_and_token(self, kind, entity_id, topic, msg_type, qos=QOS, package="kilobot_msgs"):
        """The key of `topic` (of type `package/msg/msg_type`), announced
        as a publisher (MP) or a subscription (MS) with `qos`."""
        dds_type = f"{package}::msg::dds_::{msg_type}_"
        digest = self.hashes[msg_type]
        self.tokens.append(
            self.token(f"0/{entity_id}/{kind}/%/%/{self.name}/{mangle(topic)}/{dds_type}/{digest}/{qos}")
        )
        return f"{self.domain}/{topic.lstrip('/')}/{dds_type}/{digest}"


def latched_node(endpoint, seconds, kind, topic, ros_type, digest, listen):
    """A TopicNode with one latched entity of `kind` on `topic`: the node and its key."""
    package, _, name = ros_type.split("/")
    node = TopicNode(endpoint, seconds, f"{name}={digest}", "latched", listen)
    return node, node.key_and_token(kind, 1, topic, name, TopicNode.LATCHED, package)


def late(endpoint, seconds, topic, ros_type, digest):
    node, key = latched_node(endpoint, seconds, "MS", topic, ros_type, digest, listen=False)
    received = queue.Queue()
    history = zenoh.ext.HistoryConfig(detect_late_publishers=True, max_samples=1)
    recovery = zenoh.ext.RecoveryConfig(heartbeat=True)
    _sub = zenoh.ext.declare_advanced_subscriber(
        node.zenoh_session, key, received.put, history=history, recovery=recovery, subscriber_detection=True
    )
    try:
        sample = received.get(timeout=seconds)
    except queue.Empty:
        print(f"no sample on {topic} in {seconds} s", file=sys.stderr)
        sys.exit(1)
    seq, _, gid = read_attachment(sample.attachment)
    print(json.dumps({"payload": sample.payload.to_bytes().hex(), "seq": seq, "gid": gid.hex()}), flush=True)
    node.zenoh_session.close()


def latch(endpoint, seconds, topic, ros_type, digest, payload):
    node, key = latched_node(endpoint, seconds, "MP", topic, ros_type, digest, listen=True)
    publisher = zenoh.ext.declare_advanced_publisher(
        node.zenoh_session,
        key,
        cache=zenoh.ext.CacheConfig(max_samples=1),
        sample_miss_detection=zenoh.ext.MissDetectionConfig(heartbeat=None, sporadic_heartbeat=0.5),
        publisher_detection=True,
    )
    publisher.put(bytes.fromhex(payload), attachment=attachment(1, os.urandom(16)))
    print(json.dumps({"ready": True}), flush=True)
    time.sleep(max(node.deadline - time.time(), 0))
    node.zenoh_session.close()


def drive(endpoint, seconds, robots, hashes):
    node = TopicNode(endpoint, seconds, hashes, "rule_controller")
    zenoh_session, deadline, key_and_token = node.zenoh_session, node.deadline, node.key_and_token
    readings = queue.Queue()
    entities = []

    commands = {}
    for n, robot in enumerate(robots):
        ns = f"/kilobot_{robot}"
        for k, (topic, msg_type) in enumerate([("light", "LightReading"), ("neighbours", "Neighbours")]):
            key = key_and_token("MS", 1 + 3 * n + k, f"{ns}/{topic}", msg_type)
            callback = lambda sample, robot=robot, topic=topic: readings.put((robot, topic, sample))
            entities.append(zenoh_session.declare_subscriber(key, callback))
        key = key_and_token("MP", 3 + 3 * n, f"{ns}/motor_cmd", "MotorCommand")
        # A publisher's GID: 16 bytes of its own, and its sequence numbers.
        commands[robot] = [zenoh_session.declare_publisher(key), os.urandom(16), 0]
    last = {robot: {} for robot in robots}
    while time.time() < deadline:
        try:
            robot, topic, sample = readings.get(timeout=0.5)
        except queue.Empty:
            continue
        try:
            read_attachment(sample.attachment)
            r = CdrReader(sample.payload.to_bytes())
            tick = r.u64()
            last[robot][topic] = (tick, r.f64() if topic == "light" else r.f64_seq())
            r.end()
        except (ValueError, struct.error) as e:
            print(f"/kilobot_{robot}/{topic}: {e}", file=sys.stderr)
            sys.exit(2)
        light, neighbours = last[robot].get("light"), last[robot].get("neighbours")
        if light and neighbours and light[0] == neighbours[0]:
            left, right = rule(light[1], neighbours[1])
            publisher, gid, seq = commands[robot]
            seq += 1
            commands[robot][2] = seq
            cmd = CdrWriter().u64(light[0]).f64(left).f64(right).bytes()
            publisher.put(cmd, attachment=attachment(seq, gid))
            last[robot] = {}
    zenoh_session.close()


def parse_token(key):
    """(kind, node, name, type, hash) of an rmw_zenoh liveliness token;
    name, type and hash None for a node's."""
    p = key.split("/")
    if len(p) < 9 or p[0] != "@ros2_lv":
        raise ValueError(f"not an rmw_zenoh liveliness token: {key}")
    namespace = "" if p[7] == "%" else p[7].replace("%", "/")
    node = f"{namespace}/{p[8]}"
    if p[5] == "NN":
        return p[5], node, None, None, None
    if len(p) < 13:
        raise ValueError(f"an entity token without name, type, hash and QoS: {key}")
    return p[5], node, p[9].replace("%", "/"), p[10], p[11]


def watch(endpoint, seconds, samples):
    domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    deadline = time.time() + seconds
    zenoh_session = open_zenoh_session(["tcp/127.0.0.1:0"], [endpoint])
    zid = str(zenoh_session.info.zid())
    node = "kilobot_watch"
    while True:
        tokens = [parse_token(str(r.ok.key_expr)) for r in zenoh_session.liveliness().get(f"@ros2_lv/{domain}/**") if r.ok]
        nodes = sorted({t[1] for t in tokens if t[0] == "NN"})
        publishers = {t[2]: [t[3], t[4]] for t in tokens if t[0] == "MP"}
        servers = {t[2]: [t[3], t[4]] for t in tokens if t[0] == "SS"}
        if "/kilobot_sim" in nodes and "/clock" in publishers:
            break
        if time.time() > deadline:
            print(f"no /kilobot_sim with a /clock publisher in the graph: {tokens}", file=sys.stderr)
            sys.exit(1)
        time.sleep(0.2)
    clock_type, clock_hash = publishers["/clock"]
    received = queue.Queue()
    _sub = zenoh_session.declare_subscriber(f"{domain}/clock/{clock_type}/{clock_hash}", received.put)
    _tokens = [
        zenoh_session.liveliness().declare_token(f"@ros2_lv/{domain}/{zid}/0/0/NN/%/%/{node}"),
        zenoh_session.liveliness().declare_token(
            f"@ros2_lv/{domain}/{zid}/0/1/MS/%/%/{node}/%clock/{clock_type}/{clock_hash}/::,10:,:,:,,"
        ),
    ]
    print(json.dumps({"ready": True}), flush=True)
    clock = []
    while len(clock) < samples:
        try:
            sample = received.get(timeout=max(deadline - time.time(), 0.01))
        except queue.Empty:
            print(f"{len(clock)} of {samples} /clock samples in {seconds} s", file=sys.stderr)
            sys.exit(1)
        r = CdrReader(sample.payload.to_bytes())
        sec = r.i32()
        nanosec = r.u32()
        r.end()
        seq, stamp, gid = read_attachment(sample.attachment)
        clock.append({"sec": sec, "nanosec": nanosec, "seq": seq, "gid": gid.hex()})
    print(json.dumps({"nodes": nodes, "publishers": publishers, "servers": servers, "clock": clock}), flush=True)
    zenoh_session.close()


def hostile(endpoint, seconds, hashes):
    node = TopicNode(endpoint, seconds, hashes, "hostile")
    publishers = []
    for entity_id, (topic, msg_type) in enumerate([("motor_cmd", "MotorCommand"), ("light", "LightReading")], 1):
        key = node.key_and_token("MP", entity_id, f"/kilobot_0/{topic}", msg_type)
        publishers.append((node.zenoh_session.declare_publisher(key), os.urandom(16)))
    sent = 0
    while time.time() < node.deadline:
        for publisher, gid in publishers:
            if (sent // 2) % 2:
                publisher.put(b"\xff")
            else:
                publisher.put(b"\xff", attachment=attachment(sent, gid))
            sent += 1
            if sent % 100 == 0:
                print(f"sent {sent}", flush=True)
        time.sleep(0.005)
    node.zenoh_session.close()


if __name__ == "__main__":
    mode, endpoint, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
    if mode == "serve":
        serve(endpoint, seconds, int(sys.argv[4]), int(sys.argv[5]), sys.argv[6], sys.argv[7])
    elif mode == "drive":
        drive(endpoint, seconds, [int(r) for r in sys.argv[4].split(",")], sys.argv[5])
    elif mode == "watch":
        watch(endpoint, seconds, int(sys.argv[4]))
    elif mode == "hostile":
        hostile(endpoint, seconds, sys.argv[4])
    elif mode == "late":
        late(endpoint, seconds, sys.argv[4], sys.argv[5], sys.argv[6])
    elif mode == "latch":
        latch(endpoint, seconds, sys.argv[4], sys.argv[5], sys.argv[6], sys.argv[7])
    else:
        sys.exit(f"unknown mode {mode}: serve, drive, watch, hostile, late or latch")
