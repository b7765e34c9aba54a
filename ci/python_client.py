"""Drives a live `nullspace serve` through a client generated from api/openapi.json.

`ci/python_client.sh` generates the client (openapi-python-client) and runs this against a real
server. Every operation is called, every enum value is sent (requests) or met (answers), and every
answer must parse into the generated model the schema promises — a schema the server's answers
break fails here, as it would in a user's code.

Usage: python3 ci/python_client.py BASE_URL TOKEN   (with the generated package on sys.path)
"""

import copy
import sys

from nullspace_client import AuthenticatedClient, Client
from nullspace_client.api.examples import get_example, list_examples
from nullspace_client.api.obstacles import delete_obstacle, patch_obstacle, put_obstacle
from nullspace_client.api.operations import healthz, metrics, openapi_json
from nullspace_client.api.sessions import (
    cancel_step,
    control_session,
    create_session,
    delete_session,
    get_session,
    list_sessions,
    patch_planner,
    put_joints,
    put_target,
    session_history,
    session_recording,
    step_session,
)
from nullspace_client.api.simulate import scenario_implicits, simulate
from nullspace_client.api.stream import rosbridge, stream_session
from nullspace_client.types import File
from nullspace_client.models import (
    Action,
    BaseMode,
    ControlRequest,
    CoverageSpec,
    CreateSession,
    EnvelopeSpec,
    ErrorBody,
    ImplicitsResponse,
    JointsRequest,
    Mode,
    ObjectiveSpec,
    ObstacleBody,
    ObstaclePatch,
    ObstacleResponse,
    PlannerPatch,
    PredictionSpec,
    RunState,
    SafetyMode,
    SafetyStateName,
    Scenario,
    Session,
    SessionHistory,
    SimulateResponse,
    StepRequest,
    StepCancelResponse,
    StepResponse,
    TargetSpec,
)

CALLED = set()


def call(module, expected, **kwargs):
    """Calls an operation; answers its parsed body, which must be an `expected` (None: no body)."""
    CALLED.add(module.__name__.rsplit(".", 1)[-1])
    response = module.sync_detailed(**kwargs)
    parsed = response.parsed
    if expected is None:
        assert 200 <= response.status_code < 300, (module.__name__, response.status_code, response.content)
        return None
    assert isinstance(parsed, expected), (module.__name__, response.status_code, response.content[:400])
    return parsed


def refused(module, status, field, **kwargs):
    """Calls an operation that must be refused with `status` and an ErrorBody naming `field`."""
    CALLED.add(module.__name__.rsplit(".", 1)[-1])
    response = module.sync_detailed(**kwargs)
    assert response.status_code == status, (module.__name__, response.status_code, response.content)
    assert isinstance(response.parsed, ErrorBody), response.content
    assert response.parsed.error.field == field, (response.parsed.error.field, field)


def example(client, name):
    scenario = call(get_example, Scenario, name=name, client=client)
    return scenario.to_dict()


def create(client, scenario_dict, mode=Mode.LOCKSTEP, **kwargs):
    body = CreateSession(scenario=Scenario.from_dict(scenario_dict), mode=mode, **kwargs)
    session = call(create_session, Session, client=client, body=body)
    assert session.mode == mode
    return session


def step(client, sid, steps):
    return call(step_session, StepResponse, id=sid, client=client, body=StepRequest(steps=steps)).frame


def main(base, token):
    client = AuthenticatedClient(base_url=base, token=token)
    plain = Client(base_url=base)

    # Operations without authentication.
    assert call(healthz, object, client=plain) is not None
    assert "nullspace_" in call(metrics, str, client=plain)
    spec = call(openapi_json, object, client=plain).to_dict()
    operations = {op["operationId"] for path in spec["paths"].values() for op in path.values()}

    # Authentication: a wrong token is refused with the documented body.
    wrong = AuthenticatedClient(base_url=base, token=token + "-wrong")
    response = list_sessions.sync_detailed(client=wrong)
    assert response.status_code == 401 and isinstance(response.parsed, ErrorBody), response.content

    # Every example, as the schema describes it, simulated whole through /simulate (short).
    examples = call(list_examples, object, client=client).examples
    assert len(examples) >= 4
    for info in examples:
        scenario = example(client, info.name)
        scenario["duration"] = 0.5
        result = call(simulate, SimulateResponse, client=client, body=Scenario.from_dict(scenario))
        assert len(result.frames) >= 1 and result.summary is not None, info.name
        # Its obstacles' implicit surfaces, parsed into the generated models.
        answer = call(scenario_implicits, ImplicitsResponse, client=client, body=Scenario.from_dict(scenario))
        ids = [o["id"] for o in scenario.get("obstacles", [])]
        assert list(answer.implicits.to_dict()) == ids, (info.name, ids)

    # Every planner enum value, sent in a scenario and read back from the session.
    base_scenario = example(client, "paper-5-2")
    variants = [
        ("envelope", [v.value for v in EnvelopeSpec]),
        ("objective", [v.value for v in ObjectiveSpec]),
        ("prediction", [v.value for v in PredictionSpec]),
        ("coverage", [v.value for v in CoverageSpec]),
    ]
    for key, values in variants:
        for value in values:
            scenario = copy.deepcopy(base_scenario)
            scenario.setdefault("planner", {})[key] = value
            session = create(client, scenario)
            assert session.scenario.planner.to_dict()[key] == value, (key, value)
            step(client, str(session.id), 5)
            call(delete_session, None, id=str(session.id), client=client)
    for mode in SafetyMode:
        scenario = copy.deepcopy(base_scenario)
        scenario.setdefault("planner", {})["safety"] = {"mode": mode.value}
        session = create(client, scenario)
        assert session.scenario.planner.safety.mode == mode
        call(delete_session, None, id=str(session.id), client=client)
    for sampling in ["paper", {"per_segment": 2}]:
        scenario = copy.deepcopy(base_scenario)
        scenario.setdefault("arm", {})["key_points"] = sampling
        session = create(client, scenario)
        assert len(session.frame.d_hat_point.to_dict()) > 0 if session.frame else True
        call(delete_session, None, id=str(session.id), client=client)

    # Both base modes.
    seen_bases = set()
    for name in ["paper-5-2", "free-floating-5-2"]:
        session = create(client, example(client, name))
        seen_bases.add(session.scenario.base.mode)
        frame = step(client, str(session.id), 3)
        assert (frame.base is not None) == (session.scenario.base.mode == BaseMode.FREE_FLOATING)
        call(delete_session, None, id=str(session.id), client=client)
    assert seen_bases == set(BaseMode), seen_bases

    # A realtime session: every action, every run state.
    scenario = copy.deepcopy(base_scenario)
    scenario["duration"] = 0.2
    session = create(client, scenario, mode=Mode.REALTIME, paused=True, speed=2.0)
    sid = str(session.id)
    states = {session.state}
    for action in [Action.PLAY, Action.PAUSE, Action.RESET]:
        s = call(control_session, Session, id=sid, client=client, body=ControlRequest(action=action))
        states.add(s.state)
    step(client, sid, 20)  # a paused realtime session steps; 20 ticks = its whole duration
    states.add(call(get_session, Session, id=sid, client=client).state)
    assert states == set(RunState), states
    refused(control_session, 409, None, id=sid, client=client, body=ControlRequest(action=Action.PLAY))
    call(delete_session, None, id=sid, client=client)

    # Inputs on a lockstep session: joints, target (every motion), obstacles, planner.
    session = create(client, copy.deepcopy(base_scenario))
    sid = str(session.id)
    n = len(session.scenario.initial_joints)
    call(put_joints, object, id=sid, client=client, body=JointsRequest(q=[0.1] * n))
    refused(put_joints, 422, "q", id=sid, client=client, body=JointsRequest(q=[0.1] * (n - 1)))
    pose = {"position": [0.7, 0.5, 5.5]}
    for motion in [
        {"type": "static"},
        {"type": "twist", "linear": [0.0, 0.01, 0.0]},
        {"type": "piecewise", "segments": [{"start": 0.0, "linear": [0.0, 0.0, 0.01]}]},
    ]:
        target = TargetSpec.from_dict({"pose": pose, "motion": motion})
        call(put_target, Session, id=sid, client=client, body=target)
    waypoints = TargetSpec.from_dict(
        {"motion": {"type": "waypoints", "waypoints": [{"t": 0.0, "pose": pose}, {"t": 10.0, "pose": pose}]}}
    )
    call(put_target, Session, id=sid, client=client, body=waypoints)
    shapes = [
        {"type": "sphere", "radius": 0.3},
        {"type": "ellipsoid", "semi_axes": [0.3, 0.2, 0.1]},
        {"type": "cuboid", "half_extents": [0.3, 0.2, 0.1]},
        {"type": "cylinder", "radius": 0.2, "half_height": 0.3},
        {"type": "truncated_cone", "r_mid": 0.2, "slope": -0.3, "half_height": 0.3},
        # Not cone_paper: its properties `c` and `d` meet a bug of openapi-python-client 0.29 (a
        # property named `d` shadows the dict its from_dict reads from); see docs/api.md.
        {"type": "superquadric", "semi_axes": [0.3, 0.2, 0.2], "half_exponents": [1.0, 2.0, 3.0]},
    ]
    for i, shape in enumerate(shapes):
        spec = {
            "primitives": [{"shape": shape}],
            "pose": {"position": [2.0 + i, 2.0, 3.0]},
            "motion": {"type": "twist", "linear": [0.0, -0.01, 0.0]},
        }
        body = ObstacleBody.from_dict(spec)
        answer = call(put_obstacle, ObstacleResponse, id=sid, oid=f"o{i}", client=client, body=body)
        assert answer.obstacle.id == f"o{i}", answer
    patch = ObstaclePatch.from_dict({"pose": {"position": [2.5, 2.0, 3.0]}})
    call(patch_obstacle, ObstacleResponse, id=sid, oid="o0", client=client, body=patch)
    refused(patch_obstacle, 404, None, id=sid, oid="nope", client=client, body=patch)
    call(delete_obstacle, None, id=sid, oid="o1", client=client)
    for envelope in EnvelopeSpec:
        body = PlannerPatch.from_dict({"k_max": 0.05, "envelope": envelope.value, "avoidance": True})
        s = call(patch_planner, Session, id=sid, client=client, body=body)
        assert s.scenario.planner.envelope == envelope
    refused(step_session, 422, "steps", id=sid, client=client, body=StepRequest(steps=0))
    first = step(client, sid, 1).step
    frame = step(client, sid, 10)
    assert frame.step == first + 10, (first, frame.step)
    # Nothing is stepping now: a cancel stops nothing and says so.
    cancelled = call(cancel_step, StepCancelResponse, id=sid, client=client)
    assert (cancelled.cancelled, cancelled.taken) == (0, 0), cancelled
    history = call(session_history, SessionHistory, id=sid, client=client)
    steps = [f.step for f in history.frames]
    assert steps[-11:] == list(range(first, first + 11)) and history.stride == 1, steps
    recording = call(session_recording, File, id=sid, client=client)
    assert recording.payload.read(8) == b"\x89MCAP0\r\n"  # the MCAP magic (ci/mcap_check.py reads it all)
    listed = call(list_sessions, object, client=client)
    assert sid in [str(s.id) for s in listed.sessions]

    # The stream is a WebSocket (api/asyncapi.yaml); a plain GET is refused with the documented body.
    response = stream_session.sync_detailed(id=sid, client=client)
    assert response.status_code == 400 and isinstance(response.parsed, ErrorBody), response.content
    CALLED.add("stream_session")
    # So is the rosbridge route (docs/rosbridge.md; ci/rosbridge_check.py drives it with roslibpy).
    response = rosbridge.sync_detailed(client=client)
    assert response.status_code == 400 and isinstance(response.parsed, ErrorBody), response.content
    CALLED.add("rosbridge")
    call(delete_session, None, id=sid, client=client)
    refused(get_session, 404, None, id=sid, client=client)

    # Every safety state, met in answers: an elbow dodged (avoiding), a wrist strike too fast to
    # dodge with the supervisor (ok, decelerating, halted, collision).
    seen = set()
    elbow = create(client, example(client, "fast-elbow"))
    for _ in range(60):
        seen.add(step(client, str(elbow.id), 10).safety.state)
    wrist = example(client, "fast-wrist")
    wrist.setdefault("planner", {})["safety"] = {"mode": "supervisor"}
    wrist = create(client, wrist)
    step(client, str(wrist.id), 780)
    for _ in range(60):
        seen.add(step(client, str(wrist.id), 1).safety.state)
    assert seen == set(SafetyStateName), seen

    assert CALLED >= operations, operations - CALLED
    print(f"python client: {len(CALLED)} operations, every enum value: ok")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
