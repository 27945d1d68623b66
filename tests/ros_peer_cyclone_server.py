"""A simulator and LUT controllers as a node on rmw_cyclonedds would serve
them, played by a Cyclone DDS peer (PyPI `cyclonedds`): it serves
/kilobot_<i>/set_lut for robots 0..ROBOTS-1, /kilobots/reset and
/kilobots/evaluate, every request read and every reply written in
rmw_cyclonedds's layout (a header before the message, see
`cyclone_layout` in ros_peer_cyclone.py). Used by tests/ros_tools.rs to
check that our GA calls such servers.

    python3 ros_peer_cyclone_server.py SECONDS ROBOTS EVALUATIONS

Each evaluation is answered with every robot's fitness taken from the LUT
last loaded into it (the sum of its genes, a value the test can recompute)
and prints one JSON line: {"fitness": [...], "mean_light_distance_m": ...}.
It exits after EVALUATIONS evaluations, or after SECONDS with status 1.
"""

import json
import sys
import time

import cyclonedds.idl.types as types
from ros_peer_cyclone import (
    RELIABLE,
    CycloneLayoutServer,
    EvaluateRequest,
    EvaluateResponse,
    ResetRequest,
    ResetResponse,
)
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from dataclasses import dataclass
import os


@dataclass
class SetLutRequest(IdlStruct, typename="kilobot_msgs::srv::dds_::SetLut_Request_"):
    genes: types.sequence[types.float64]


@dataclass
class SetLutResponse(IdlStruct, typename="kilobot_msgs::srv::dds_::SetLut_Response_"):
    success: bool
    message: str


# What the evaluations answer besides fitness, for the test to find in
# generations.csv.
MEAN_LIGHT_DISTANCE_M = 0.125


def main():
    deadline = time.time() + float(sys.argv[1])
    robots = int(sys.argv[2])
    evaluations = int(sys.argv[3])
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    luts = {}
    set_lut = [
        CycloneLayoutServer(dp, f"/kilobot_{i}/set_lut", SetLutRequest, SetLutResponse, RELIABLE) for i in range(robots)
    ]
    reset = CycloneLayoutServer(dp, "/kilobots/reset", ResetRequest, ResetResponse, RELIABLE)
    evaluate = CycloneLayoutServer(dp, "/kilobots/evaluate", EvaluateRequest, EvaluateResponse, RELIABLE)
    answered = {}
    while time.time() < deadline and len(answered) < evaluations:
        for i, server in enumerate(set_lut):
            for req in server.requests():
                ok = len(req.genes) == 20
                if ok:
                    luts[i] = list(req.genes)
                server.reply(req, SetLutResponse(ok, "" if ok else f"{len(req.genes)} genes, not 20"))
        for req in reset.requests():
            reset.reply(req, ResetResponse(True, ""))
        for req in evaluate.requests():
            # A resent request (the same call id) gets the first answer.
            if req.call_id not in answered:
                fitness = [sum(luts.get(i, [])) for i in range(robots)]
                answered[req.call_id] = EvaluateResponse(
                    True, "", fitness, MEAN_LIGHT_DISTANCE_M, 0.0, 1, 1.0, [], 0, [], [], []
                )
                print(json.dumps({"fitness": fitness, "mean_light_distance_m": MEAN_LIGHT_DISTANCE_M}), flush=True)
            evaluate.reply(req, answered[req.call_id])
        time.sleep(0.002)
    # Replies still in flight reach the GA before this participant goes.
    time.sleep(1)
    sys.exit(0 if len(answered) >= evaluations else 1)


if __name__ == "__main__":
    main()
