"""The package against a live server: create, step, patch, stream, DataFrame.

    NULLSPACE_URL=http://127.0.0.1:8080 [NULLSPACE_TOKEN=…] pytest clients/python/tests

`ci/python_package.sh` starts a server (with a token) and runs this. Without NULLSPACE_URL every
test fails: they need a server.
"""

import asyncio
import io
import json
import math
import os

import httpx
import pandas as pd
import pytest

import nullspace
from nullspace.generated.models import Frame, RunState, SafetyStateName


@pytest.fixture(scope="module")
def client():
    url = os.environ.get("NULLSPACE_URL")
    if not url:
        pytest.fail("set NULLSPACE_URL to a running server (and NULLSPACE_TOKEN if it has one)")
    return nullspace.Client(url, token=os.environ.get("NULLSPACE_TOKEN"))


def short(client, name="paper-5-2", duration=5.0):
    scenario = client.example(name)
    scenario["duration"] = duration
    return scenario


def test_create_step_and_patch_a_session(client):
    session = client.create_session(short(client))
    sid = str(session.id)
    try:
        assert session.mode.value == "lockstep" and session.steps == 0
        first = client.step(sid, 1)
        frame = client.step(sid, 10)
        assert isinstance(frame, Frame) and frame.step == first.step + 10
        assert math.isclose(frame.t, frame.step * session.scenario.planner.dt)

        # A measured pose at session time t; the next Frame has the sphere there (it moved on
        # by its twist for at most a tick since).
        t = frame.t + 0.01
        spec = client.patch_obstacle(sid, "sphere", pose={"position": [0.2, 3.9, 2.7]}, t=t)
        assert spec.id == "sphere" and spec.pose.position == [0.2, 3.9, 2.7]
        moved = client.step(sid, 1).obstacles.to_dict()["sphere"]["position"]
        assert all(abs(a - b) < 1e-3 for a, b in zip(moved, [0.2, 3.9, 2.7], strict=True)), moved

        patched = client.patch_planner(sid, k_max=0.05, lambda_=4.0)
        assert patched.scenario.planner.k_max == 0.05 and patched.scenario.planner.lambda_ == 4.0
        assert client.patch_planner(sid, {"avoidance": False}).scenario.planner.avoidance is False
        assert sid in [str(s.id) for s in client.sessions()]
        assert client.session(sid).steps == frame.step + 2
    finally:
        client.delete_session(sid)


def test_refusals_are_api_errors_naming_the_field(client):
    session = client.create_session(short(client))
    sid = str(session.id)
    try:
        with pytest.raises(nullspace.ApiError) as refused:
            client.step(sid, 0)
        assert (refused.value.status, refused.value.code, refused.value.field) == (422, "invalid", "steps")
        with pytest.raises(nullspace.ApiError) as refused:
            client.patch_obstacle(sid, "no-such-obstacle", pose={"position": [0, 0, 0]})
        assert refused.value.status == 404
        with pytest.raises(TypeError):
            client.patch_planner(sid, {"k_max": 0.05}, lambda_=3.0)
    finally:
        client.delete_session(sid)
    with pytest.raises(nullspace.ApiError) as refused:
        client.session(sid)
    assert (refused.value.status, refused.value.code) == (404, "not_found")
    if client.token is not None:
        wrong = nullspace.Client(client.base_url, token=client.token + "-wrong")
        with pytest.raises(nullspace.ApiError) as refused:
            wrong.sessions()
        assert refused.value.status == 401


def test_the_stream_delivers_every_frame_stepped_and_the_events(client):
    session = client.create_session(short(client))
    sid = str(session.id)

    async def follow():
        got = []
        async with client.subscribe(sid) as stream:
            assert str(stream.session.id) == sid
            for _ in range(5):
                last = await asyncio.to_thread(client.step, sid, 1)
                async for frame in stream:
                    got.append(frame)
                    if frame.step == last.step:
                        break
            await asyncio.to_thread(client.patch_obstacle, sid, "sphere", pose={"position": [0.0, 4.0, 2.6]})
            await asyncio.to_thread(client.delete_session, sid)
            # The deletion ends the iteration (the server closes the socket).
            rest = [frame async for frame in stream]
            return got, rest, [e["event"] for e in stream.events]

    got, rest, events = asyncio.run(follow())
    assert [f.step for f in got] == [0, 1, 2, 3, 4]
    assert rest == []
    assert "obstacles_changed" in events and events[-1] == "session_deleted", events


def test_stream_yields_frames_of_a_playing_session_and_refuses_a_bad_every(client):
    session = client.create_session(short(client, duration=60.0), mode="realtime", speed=5.0)
    sid = str(session.id)

    async def three():
        return [frame async for frame in client.stream(sid, limit=3)]

    async def bad_every():
        async with client.subscribe(sid, every=0) as stream:
            async for _ in stream:
                pass

    try:
        frames = asyncio.run(three())
        steps = [f.step for f in frames]
        assert len(steps) == 3 and steps == sorted(set(steps)), steps
        assert client.session(sid).state == RunState.PLAYING
        with pytest.raises(nullspace.ApiError) as refused:
            asyncio.run(bad_every())
        assert refused.value.field == "every"
    finally:
        client.delete_session(sid)


def test_a_compact_stream_gives_the_members_subscribed(client):
    session = client.create_session(short(client))
    sid = str(session.id)

    async def compact():
        async with client.subscribe(sid, fields=["q", "d_min"]) as stream:
            # The subscription is answered before the step's frame is published.
            await asyncio.sleep(0.2)
            last = await asyncio.to_thread(client.step, sid, 3)
            async for frame in stream:
                if frame["t"] == last.t:
                    return frame

    async def unknown_member():
        async with client.subscribe(sid, fields=["q", "colour"]) as stream:
            await asyncio.to_thread(client.step, sid, 1)
            async for _ in stream:
                pass

    try:
        frame = asyncio.run(compact())
        assert set(frame) == {"t", "q", "d_min"}, frame
        assert len(frame["q"]) == 7 and all(math.isfinite(x) for x in frame["q"])
        with pytest.raises(nullspace.ApiError) as refused:
            asyncio.run(unknown_member())
        assert refused.value.field == "fields[1]"
    finally:
        client.delete_session(sid)


def test_the_dataframe_is_trace_csv(client):
    """The server's own trace.csv (POST /simulate, Accept: text/csv) against the DataFrame of the
    same run's Frames: the same columns, in the same order, with the same values."""
    scenario = short(client, "stress-crossing", duration=0.5)
    frames = client.simulate(scenario).frames
    headers = {"Accept": "text/csv"}
    if client.token is not None:
        headers["Authorization"] = f"Bearer {client.token}"
    answer = httpx.post(f"{client.base_url}/api/v1/simulate", json=scenario, headers=headers)
    assert answer.status_code == 200, answer.text
    csv = pd.read_csv(io.StringIO(answer.text))
    df = nullspace.frames_to_dataframe(frames)
    assert list(df.columns) == ["t", "step", *csv.columns[1:]]
    assert list(df["step"]) == list(range(len(csv)))
    assert list(df["alarm"]) == [bool(a) for a in csv["alarm"]]
    numeric = [c for c in csv.columns if c not in ("alarm", "safety_state")]
    pd.testing.assert_frame_equal(df[numeric], csv[numeric], check_exact=True, check_dtype=False)
    assert list(df["safety_state"]) == list(csv["safety_state"])
    assert set(df["safety_state"]) <= {s.value for s in SafetyStateName}
    assert (df["ee_qw"] >= 0).all()


def test_read_jsonl_and_dicts_give_the_same_dataframe(client, tmp_path):
    frames = client.simulate(short(client, duration=0.3)).frames
    trace = tmp_path / "trace.jsonl"
    trace.write_text("".join(json.dumps(f.to_dict()) + "\n" for f in frames))
    from_file = nullspace.read_jsonl(trace)
    pd.testing.assert_frame_equal(from_file, nullspace.frames_to_dataframe(frames))
    pd.testing.assert_frame_equal(from_file, nullspace.frames_to_dataframe(f.to_dict() for f in frames))
    empty = nullspace.frames_to_dataframe([])
    assert len(empty) == 0 and list(empty.columns[:2]) == ["t", "step"] and "ee_qz" in empty.columns
    with pytest.raises(TypeError):
        nullspace.frames_to_dataframe([42])
