"""Schemathesis hooks: the server's rules that relate two fields, which JSON Schema cannot state.

Each rule is written in the field's description in api/openapi.json and enforced by the server
with a 422 naming the field; a generated body that breaks one is *not* schema-valid in truth, so
`map_body` repairs it (the least change that obeys the rule) before it is sent. Everything else
the generator produces goes out as generated. Loaded with SCHEMATHESIS_HOOKS=ci.schemathesis_hooks
(ci/schemathesis.sh).
"""

import copy
import math

import schemathesis
from schemathesis.generation import GenerationMode

# The server's limits and defaults (src/sim/scenario.rs): ticks per run (a session's, and a
# POST /simulate's: src/server/routes/simulate.rs), planner.dt.
MAX_STEPS = 1_000_000
MAX_SIMULATE_STEPS = 100_000
DEFAULT_DT = 0.01
DEFAULT_GAIN = 0.5
MAX_SIZE = 1e4
# Ticks of one generated step request. A request still unanswered after REQUEST_TIMEOUT (120 s,
# src/server/mod.rs) is a documented 503, and a generated session can be heavy enough (1,000
# obstacles of 64 primitives: tens of ms a tick in the dev build) that 100,000 ticks take far
# longer; schemathesis counts any 5xx as a failure. Until a long step is cancellable and reports
# progress (issue #19), the fuzz asks for at most this many in the cases meant to be valid; the
# 100,000 bound still meets the negative cases unrepaired.
FUZZ_MAX_STEP_TICKS = 1_000
# The paper's arm: the joint count of every generated session (see _one_joint_count).
PAPER_JOINTS = 7


def _repair(node, max_steps):
    if isinstance(node, list):
        for item in node:
            _repair(item, max_steps)
        return
    if not isinstance(node, dict):
        return
    for value in node.values():
        _repair(value, max_steps)
    if isinstance(node.get("initial_joints"), list):
        _one_joint_count(node)
    # Piecewise twist: the first segment starts at 0, starts increase strictly.
    segments = node.get("segments")
    if isinstance(segments, list) and all(isinstance(s, dict) for s in segments):
        for i, s in enumerate(segments):
            s["start"] = float(i)
    # Waypoints: times increase strictly.
    waypoints = node.get("waypoints")
    if isinstance(waypoints, list) and all(isinstance(w, dict) for w in waypoints):
        for i, w in enumerate(waypoints):
            w["t"] = float(i)
    # A cone has a positive radius somewhere: d + c > 0, r_mid + |slope|·half_height > 0.
    if node.get("type") == "cone_paper" and _num(node.get("d")) and _num(node.get("c")):
        if node["d"] + node["c"] <= 0:
            node["d"] = 1.0
    if node.get("type") == "truncated_cone" and all(
        _num(node.get(k)) for k in ("r_mid", "slope", "half_height")
    ):
        if node["r_mid"] + abs(node["slope"]) * node["half_height"] <= 0:
            node["r_mid"] = 1.0
    # A primitive's offset lies within 1e4 m of its body's origin (Euclidean).
    offset = node.get("offset")
    if isinstance(offset, dict) and isinstance(offset.get("position"), list):
        p = offset["position"]
        if len(p) == 3 and all(_num(x) for x in p):
            norm = math.sqrt(sum(x * x for x in p))
            if norm > MAX_SIZE:
                offset["position"] = [x * (MAX_SIZE / norm) * 0.999 for x in p]
    # A base's mass properties and initial pose are for a free-floating one only.
    base = node.get("base")
    if isinstance(base, dict) and base.get("mode") != "free_floating":
        base.pop("mass_properties", None)
        base.pop("initial_pose", None)
    # An inertia tensor is symmetric, positive definite and meets the triangle inequality: a
    # sphere's, of the size of its largest diagonal entry.
    inertia = node.get("inertia")
    if isinstance(inertia, list) and len(inertia) == 3 and all(
        isinstance(r, list) and len(r) == 3 and all(_num(x) for x in r) for r in inertia
    ):
        v = min(max(max(abs(inertia[i][i]) for i in range(3)), 1e-3), 1e18)
        node["inertia"] = [[v if i == j else 0.0 for j in range(3)] for i in range(3)]
    # A quaternion is normalised, so it must not be zero.
    q = node.get("quaternion")
    if isinstance(q, dict) and all(_num(q.get(k)) and q[k] == 0 for k in "wxyz"):
        q["w"] = 1.0
    # Obstacle ids are unique within a scenario.
    obstacles = node.get("obstacles")
    if isinstance(obstacles, list):
        seen = set()
        for i, o in enumerate(obstacles):
            if isinstance(o, dict) and isinstance(o.get("id"), str):
                if o["id"] in seen:
                    o["id"] = f"{o['id'][:50]}-{i}"
                seen.add(o["id"])
    # A run is at most `max_steps` ticks of planner.dt; the tracking gains keep gain·dt <= 1.
    planner = node.get("planner")
    planner = planner if isinstance(planner, dict) else {}
    dt = planner.get("dt") if _num(planner.get("dt")) and planner["dt"] > 0 else DEFAULT_DT
    if _num(node.get("duration")) and node["duration"] / dt > max_steps:
        node["duration"] = dt * 100
    # (The gains default to DEFAULT_GAIN: a long dt alone can break the rule.)
    if isinstance(node.get("planner"), dict):
        tracking = planner.get("tracking")
        if tracking is None and DEFAULT_GAIN * dt > 1:
            tracking = planner["tracking"] = {}
        if isinstance(tracking, dict):
            for key in ("position_gain", "rotation_gain"):
                gain = tracking.get(key, DEFAULT_GAIN)
                if _num(gain) and gain * dt > 1:
                    tracking[key] = 0.999 / dt


def _fit(node, key, n, pad):
    """`node[key]`, a list, cut or padded (with `pad`, or a copy of its first item) to n items."""
    items = node.get(key)
    if isinstance(items, list):
        if not items and pad is None:
            node.pop(key)
            return
        filler = pad if pad is not None else items[0]
        node[key] = (items + [copy.deepcopy(filler) for _ in range(n)])[:n]


def _one_joint_count(scenario):
    """Every per-joint list fits the arm (src/sim/scenario.rs): the fuzz keeps the paper's arm of
    7 joints (its 5 link segments), so that a generated PUT /joints of 7 angles fits every session
    too; arms of other joint counts are tested through tests/joints.rs. No URDF (a generated
    string is no robot: tests/urdf.rs) and no position limits (a generated initial pose or PUT
    /joints outside them is refused by design: tests/joint_limits.rs)."""
    arm = scenario.get("arm")
    if isinstance(arm, dict):
        arm.pop("dh", None)
        arm.pop("urdf", None)
        arm.pop("joint_limits", None)
        _fit(arm, "link_radii", 5, 0.0)
        _fit(arm, "joint_rate_limits", PAPER_JOINTS, 1.0)
    _fit(scenario, "initial_joints", PAPER_JOINTS, 0.0)
    base = scenario.get("base")
    if isinstance(base, dict) and isinstance(base.get("mass_properties"), dict):
        _fit(base["mass_properties"], "links", PAPER_JOINTS, None)


def _num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@schemathesis.hook
def map_case(context, case):
    # Every phase (the coverage phase too) passes here. Only a case meant to be valid is
    # repaired: a negative one must reach the server with its violation intact.
    meta = case.meta
    negative = meta is not None and meta.generation.mode == GenerationMode.NEGATIVE
    if not negative and isinstance(case.body, (dict, list)):
        simulate = case.path.endswith("/simulate")
        _repair(case.body, MAX_SIMULATE_STEPS if simulate else MAX_STEPS)
        steps = case.body.get("steps") if isinstance(case.body, dict) else None
        if case.path.endswith("/step") and _num(steps) and steps > FUZZ_MAX_STEP_TICKS:
            case.body["steps"] = FUZZ_MAX_STEP_TICKS
        if case.path.endswith("/joints") and isinstance(case.body, dict):
            _fit(case.body, "q", PAPER_JOINTS, 0.0)
    return case
