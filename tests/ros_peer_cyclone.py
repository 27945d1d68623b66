"""A ROS 2 tool's view of a running kilobots graph, from another vendor's DDS
(Cyclone DDS, PyPI `cyclonedds`), as `ros2 node list`, `ros2 topic info -v`,
`ros2 param` and rqt_console see it. Used by tests/ros_tools.rs, which
starts the graph and checks the JSON this prints.

    python3 ros_peer_cyclone.py SECONDS NODES TOPICS [DISTRO]

It waits (at most SECONDS in all) until every node of the comma-separated
NODES is in ros_discovery_info and every DDS topic of TOPICS is published.
DISTRO humble reads ros_discovery_info as Humble lays it out (24-byte
ids) and reports only what it saw there; default: Jazzy's (16 bytes) and
every check.

Loopback only: Cyclone is told to use 127.0.0.1 and unicast discovery
(CYCLONEDDS_URI below), as our participants do.
"""

import json
import os
import sys
import time
from dataclasses import dataclass
from types import new_class

os.environ["CYCLONEDDS_URI"] = (
    "<CycloneDDS><Domain id='any'><General><Interfaces>"
    "<NetworkInterface address='127.0.0.1'/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>119</MaxAutoParticipantIndex>"
    "<Peers><Peer address='127.0.0.1'/></Peers></Discovery></Domain></CycloneDDS>"
)

import cyclonedds.idl.types as types  # noqa: E402
from cyclonedds.builtin import (  # noqa: E402
    BuiltinDataReader,
    BuiltinTopicDcpsParticipant,
    BuiltinTopicDcpsPublication,
)
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.qos import Policy, Qos  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


def idl_struct(name, typename, fields):
    """A dataclass IDL struct of DDS type `typename` with `fields` (name:
    type, in order), made at run time."""
    struct = new_class(name, (IdlStruct,), {"typename": typename}, lambda ns: ns["__annotations__"].update(fields))
    return dataclass(struct)


def discovery_info_type(gid_bytes):
    """rmw_dds_common's ParticipantEntitiesInfo, the type of the
    ros_discovery_info topic, with entity ids (Gid) of `gid_bytes` bytes:
    16 from Iron on, 24 in Humble."""
    dds = "rmw_dds_common::msg::dds_::"
    gid = idl_struct("Gid", f"{dds}Gid_", {"data": types.array[types.uint8, gid_bytes]})
    node = idl_struct(
        "NodeEntitiesInfo",
        f"{dds}NodeEntitiesInfo_",
        {
            "node_namespace": str,
            "node_name": str,
            "reader_gid_seq": types.sequence[gid],
            "writer_gid_seq": types.sequence[gid],
        },
    )
    return idl_struct(
        "ParticipantEntitiesInfo",
        f"{dds}ParticipantEntitiesInfo_",
        {"gid": gid, "node_entities_info_seq": types.sequence[node]},
    )


# rcl_interfaces: parameters and the log.
@dataclass
class ParameterValue(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterValue_"):
    type: types.uint8
    bool_value: bool
    integer_value: types.int64
    double_value: types.float64
    string_value: str
    byte_array_value: types.sequence[types.uint8]
    bool_array_value: types.sequence[bool]
    integer_array_value: types.sequence[types.int64]
    double_array_value: types.sequence[types.float64]
    string_array_value: types.sequence[str]


@dataclass
class Parameter(IdlStruct, typename="rcl_interfaces::msg::dds_::Parameter_"):
    name: str
    value: ParameterValue


@dataclass
class ListRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Request_"):
    prefixes: types.sequence[str]
    depth: types.uint64


@dataclass
class ListResult(IdlStruct, typename="rcl_interfaces::msg::dds_::ListParametersResult_"):
    names: types.sequence[str]
    prefixes: types.sequence[str]


@dataclass
class ListResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Response_"):
    result: ListResult


@dataclass
class GetRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Request_"):
    names: types.sequence[str]


@dataclass
class GetResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Response_"):
    values: types.sequence[ParameterValue]


@dataclass
class SetRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Request_"):
    parameters: types.sequence[Parameter]


@dataclass
class SetResult(IdlStruct, typename="rcl_interfaces::msg::dds_::SetParametersResult_"):
    successful: bool
    reason: str


@dataclass
class SetResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Response_"):
    results: types.sequence[SetResult]


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: types.int32
    nanosec: types.uint32


@dataclass
class Log(IdlStruct, typename="rcl_interfaces::msg::dds_::Log_"):
    stamp: Time
    level: types.uint8
    name: str
    msg: str
    file: str
    function: str
    line: types.uint32


# kilobot_msgs: the simulator's services.
@dataclass
class ResetRequest(IdlStruct, typename="kilobot_msgs::srv::dds_::Reset_Request_"):
    trial_seed: types.uint64
    evaluation_index: types.uint64
    scenario: str


@dataclass
class ResetResponse(IdlStruct, typename="kilobot_msgs::srv::dds_::Reset_Response_"):
    success: bool
    message: str


@dataclass
class EvaluateRequest(IdlStruct, typename="kilobot_msgs::srv::dds_::Evaluate_Request_"):
    trial_seed: types.uint64
    evaluation_index: types.uint64
    fingerprint: str
    call_id: types.uint64


@dataclass
class EvaluateResponse(IdlStruct, typename="kilobot_msgs::srv::dds_::Evaluate_Response_"):
    success: bool
    message: str
    fitness: types.sequence[types.float64]
    mean_light_distance_m: types.float64
    phototaxis_fraction: types.float64
    clusters: types.uint32
    largest_cluster_fraction: types.float64
    silent_robots: types.sequence[types.uint32]
    silent_since_tick: types.uint64
    dropped_topics: types.sequence[str]
    dropped_reasons: types.sequence[str]
    dropped_counts: types.sequence[types.uint64]


def cyclone_layout(cls):
    """Request or reply type `cls` as rmw_cyclonedds lays it out
    (rmw_cyclonedds_cpp/src/serdata.hpp, `cdds_request_header_t`, written
    before the message by serdata.cpp): the client's request-writer
    instance handle (uint64) and the request's number (int64), then the
    message's own fields. The server sends both back unchanged."""
    fields = {"client": types.uint64, "number": types.int64, **cls.__annotations__}
    return idl_struct(f"Cyclone{cls.__name__}", cls.__idl_typename__, fields)


class CycloneLayoutServer:
    """One service served in rmw_cyclonedds's layout: each request read
    with its header (`client`, `number`, then the request's fields), each
    reply written with the header of the request it answers."""

    def __init__(self, dp, service, req_type, resp_type, qos):
        self.req_t, self.resp_t = cyclone_layout(req_type), cyclone_layout(resp_type)
        self.reader = DataReader(dp, Topic(dp, f"rq{service}Request", self.req_t), qos=qos)
        self.writer = DataWriter(dp, Topic(dp, f"rr{service}Reply", self.resp_t), qos=qos)

    def requests(self):
        return self.reader.take(N=100)

    def reply(self, request, response):
        self.writer.write(self.resp_t(request.client, request.number, **vars(response)))


# A request too short for the simulator's evaluate service: it must be
# dropped, counted, and said on /rosout.
@dataclass
class Garbage(IdlStruct, typename="kilobot_msgs::srv::dds_::Evaluate_Request_"):
    x: types.uint8


RELIABLE = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(100))
# Keep all: ros_discovery_info has no key, so a kept-last history holds the
# last samples of all participants together, and a late joiner gets every
# participant's whole history at once (the last ones may all be one
# participant's).
LATCHED = Qos(
    Policy.Reliability.Reliable(duration(seconds=1)),
    Policy.Durability.TransientLocal,
    Policy.History.KeepAll,
)


def user_data(qos):
    try:
        ud = qos[Policy.Userdata]
    except KeyError:
        return ""
    return bytes(ud.data).decode(errors="replace") if ud is not None else ""


def call(dp, service, req_type, resp_type, request, deadline):
    """A ROS 2 service call in Fast DDS's layout (no header in the
    payload), repeated until an answer comes: Cyclone matches later than
    the Rust side."""
    req_topic = Topic(dp, f"rq{service}Request", req_type)
    resp_topic = Topic(dp, f"rr{service}Reply", resp_type)
    writer = DataWriter(dp, req_topic, qos=RELIABLE)
    reader = DataReader(dp, resp_topic, qos=RELIABLE)
    while time.time() < deadline:
        writer.write(request)
        for _ in range(10):
            got = reader.take(N=1)
            if got:
                return got[0]
            time.sleep(0.05)
    return None


# The client id this peer writes in rmw_cyclonedds's header (an instance
# handle: any 64-bit value).
CYCLONE_CLIENT = 0x8877665544332211


def call_cyclone(dp, service, req_type, resp_type, request, deadline):
    """A ROS 2 service call in rmw_cyclonedds's layout: the request with
    the header in front; the reply's message, and whether its header is
    the request's, or None when no reply came."""
    req_t, resp_t = cyclone_layout(req_type), cyclone_layout(resp_type)
    writer = DataWriter(dp, Topic(dp, f"rq{service}Request", req_t), qos=RELIABLE)
    reader = DataReader(dp, Topic(dp, f"rr{service}Reply", resp_t), qos=RELIABLE)
    number = 0
    while time.time() < deadline:
        number += 1
        writer.write(req_t(CYCLONE_CLIENT, number, **vars(request)))
        for _ in range(10):
            for got in reader.take(N=1):
                fields = {k: getattr(got, k) for k in resp_type.__annotations__}
                return resp_type(**fields), got.client == CYCLONE_CLIENT and 1 <= got.number <= number
            time.sleep(0.05)
    return None, False


def main():
    seconds = float(sys.argv[1])
    want_nodes = set(sys.argv[2].split(","))
    want_topics = set(sys.argv[3].split(","))
    distro = sys.argv[4] if len(sys.argv) > 4 else "jazzy"
    deadline = time.time() + seconds
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    participants = BuiltinDataReader(dp, BuiltinTopicDcpsParticipant)
    publications = BuiltinDataReader(dp, BuiltinTopicDcpsPublication)
    discovery_type = discovery_info_type(24 if distro == "humble" else 16)
    discovery = DataReader(dp, Topic(dp, "ros_discovery_info", discovery_type), qos=LATCHED)
    rosout = DataReader(dp, Topic(dp, "rt/rosout", Log), qos=LATCHED)

    out = {"participant_user_data": [], "publications": {}, "nodes": [], "rosout": []}
    nodes = {}
    # Per participant: each node's writers, as ros_discovery_info lists them.
    writers = {}
    # Who is there: participants, publications, nodes.
    def complete():
        seen = {n for ns in nodes.values() for n in ns}
        return want_nodes <= seen and want_topics <= set(out["publications"])

    while time.time() < deadline and not complete():
        for p in participants.take(N=100):
            if p.key != dp.guid:
                out["participant_user_data"].append(user_data(p.qos))
        for p in publications.take(N=1000):
            out["publications"][p.topic_name] = {"type": p.type_name, "user_data": user_data(p.qos)}
        for info in discovery.take(N=100):
            key = bytes(info.gid.data).hex()
            nodes[key] = [f"{n.node_namespace.rstrip('/')}/{n.node_name}" for n in info.node_entities_info_seq]
            writers[key] = {
                f"{n.node_namespace.rstrip('/')}/{n.node_name}": [bytes(g.data).hex() for g in n.writer_gid_seq]
                for n in info.node_entities_info_seq
            }
        time.sleep(0.1)
    out["nodes"] = sorted({n for ns in nodes.values() for n in ns})
    out["node_writers"] = list(writers.values())
    if distro == "humble":
        # Humble's tools see the nodes; the rest is Jazzy's.
        print(json.dumps(out))
        return

    # Parameters, as `ros2 param list / get / set` ask for them.
    listed = call(dp, "/kilobot_sim/list_parameters", ListRequest, ListResponse, ListRequest([], 0), deadline)
    out["list"] = list(listed.result.names) if listed else None
    names = ["sim.robots.count", "sim.arena.size_m", "experiment", "no_such"]
    got = call(dp, "/kilobot_sim/get_parameters", GetRequest, GetResponse, GetRequest(names), deadline)
    out["get"] = (
        {
            n: {"type": v.type, "integer": v.integer_value, "double": v.double_value, "string": v.string_value}
            for n, v in zip(names, got.values)
        }
        if got
        else None
    )
    value = ParameterValue(2, False, 7, 0.0, "", [], [], [], [], [])
    setr = call(dp, "/kilobot_sim/set_parameters", SetRequest, SetResponse, SetRequest([Parameter("sim.robots.count", value)]), deadline)
    out["set"] = [{"successful": r.successful, "reason": r.reason} for r in setr.results] if setr else None

    # The simulator's services in Fast DDS's layout.
    reset = call(dp, "/kilobots/reset", ResetRequest, ResetResponse, ResetRequest(7, 0, ""), deadline)
    out["reset"] = {"success": reset.success, "message": reset.message} if reset else None

    # The same services and parameters in rmw_cyclonedds's layout, from a
    # participant of their own (the types differ from the ones above under
    # the same names, as they do between the two RMWs).
    cdp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    cyclone = {}
    got, echoed = call_cyclone(cdp, "/kilobot_sim/list_parameters", ListRequest, ListResponse, ListRequest([], 0), deadline)
    cyclone["list"] = {"names": list(got.result.names), "echoed": echoed} if got else None
    got, echoed = call_cyclone(cdp, "/kilobot_sim/get_parameters", GetRequest, GetResponse, GetRequest(["sim.robots.count"]), deadline)
    cyclone["get"] = {"integer": got.values[0].integer_value, "echoed": echoed} if got else None
    got, echoed = call_cyclone(cdp, "/kilobots/reset", ResetRequest, ResetResponse, ResetRequest(7, 0, ""), deadline)
    cyclone["reset"] = {"success": got.success, "message": got.message, "echoed": echoed} if got else None
    request = EvaluateRequest(7, 0, "not-this-config", 0)
    got, echoed = call_cyclone(cdp, "/kilobots/evaluate", EvaluateRequest, EvaluateResponse, request, deadline)
    cyclone["evaluate"] = {"success": got.success, "message": got.message, "echoed": echoed} if got else None
    out["cyclone_layout"] = cyclone

    # A malformed evaluate request: the simulator says so on /rosout.
    garbage = DataWriter(dp, Topic(dp, "rq/kilobots/evaluateRequest", Garbage), qos=RELIABLE)
    while time.time() < deadline and not out["rosout"]:
        garbage.write(Garbage(1))
        time.sleep(0.2)
        for m in rosout.take(N=100):
            out["rosout"].append({"name": m.name, "level": m.level, "msg": m.msg})
    print(json.dumps(out))


if __name__ == "__main__":
    main()
