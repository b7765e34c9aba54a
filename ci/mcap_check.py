"""MCAP recordings read back by the tools their users have (ci/mcap_check.sh runs this).

Two recordings: `nullspace simulate --mcap` against its trace.jsonl, and a live session's
`GET /sessions/{id}/recording.mcap` against its `GET /sessions/{id}/history`. For each, with the
`mcap` reader: the channel set, schema names and encodings, one message per frame on every channel
at the frame's time, every JSON message valid against its channel's JSON Schema (`jsonschema`),
and the JSON channels' values the frames'; with `rosbags` (the ROS 2 Humble type store): every
JointState deserialised from CDR, names q1…q7 and position/velocity equal to the frame's q, q̇.

Usage: mcap_check.py trace TRACE.jsonl FILE.mcap | mcap_check.py server URL TOKEN
"""

import io
import json
import sys
import urllib.request

import jsonschema
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

# topic → (schema name, schema encoding, message encoding)
CHANNELS = {
    "/joint_states": ("sensor_msgs/msg/JointState", "ros2msg", "cdr"),
    "/tf": ("foxglove.FrameTransforms", "jsonschema", "json"),
    "/scene": ("foxglove.SceneUpdate", "jsonschema", "json"),
    "/d_hat": ("nullspace.DHat", "jsonschema", "json"),
    "/clearance": ("nullspace.Clearance", "jsonschema", "json"),
    "/gain": ("nullspace.Gain", "jsonschema", "json"),
    "/safety": ("nullspace.Safety", "jsonschema", "json"),
}
JOINTS = [f"q{i}" for i in range(1, 8)]
TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)


def ns(t):
    return round(t * 1e9)


def check(label, data, frames):
    """Checks one recording (bytes) against its frames (parsed JSON)."""
    reader = make_reader(io.BytesIO(data))
    summary = reader.get_summary()
    assert summary is not None, f"{label}: no summary section"
    found = {}
    for ch in summary.channels.values():
        schema = summary.schemas[ch.schema_id]
        found[ch.topic] = (schema.name, schema.encoding, ch.message_encoding)
    assert found == CHANNELS, (label, found)
    validators = {}
    for ch in summary.channels.values():
        schema = summary.schemas[ch.schema_id]
        if schema.encoding == "jsonschema":
            doc = json.loads(schema.data)
            cls = jsonschema.validators.validator_for(doc)
            cls.check_schema(doc)
            validators[ch.topic] = cls(doc)
    messages = {topic: [] for topic in CHANNELS}
    for _schema, channel, message in reader.iter_messages(log_time_order=True):
        messages[channel.topic].append(message)
    times = [ns(f["t"]) for f in frames]
    for topic, ms in messages.items():
        assert len(ms) == len(frames), (label, topic, len(ms), len(frames))
        assert [m.log_time for m in ms] == times, (label, topic)
    for topic, validator in validators.items():
        for m in messages[topic]:
            validator.validate(json.loads(m.data))
    for f, m in zip(frames, messages["/joint_states"]):
        js = TYPESTORE.deserialize_cdr(m.data, "sensor_msgs/msg/JointState")
        assert list(js.name) == JOINTS, (label, js.name)
        assert js.position.tolist() == f["q"], (label, f["t"], js.position, f["q"])
        assert js.velocity.tolist() == f["qdot"], (label, f["t"])
        assert len(js.effort) == 0
        assert js.header.stamp.sec * 10**9 + js.header.stamp.nanosec == ns(f["t"])
        assert js.header.frame_id == "base"
    for f, m in zip(frames, messages["/d_hat"]):
        d = json.loads(m.data)
        assert d["d_hat"] == f["d_hat"] and d["d_min"] == f["d_min"], (label, f["t"])
    for f, m in zip(frames, messages["/clearance"]):
        assert json.loads(m.data)["clearance"] == f["clearance"], (label, f["t"])
    for f, m in zip(frames, messages["/gain"]):
        assert json.loads(m.data)["k"] == f["k"], (label, f["t"])
    for f, m in zip(frames, messages["/safety"]):
        s = json.loads(m.data)
        assert s["state"] == f["safety"]["state"] and s["alarm"] == f["alarm"], (label, f["t"])
    ids = set(frames[-1]["obstacles"])
    last = json.loads(messages["/scene"][-1].data)
    drawn = {e["id"] for e in last["entities"]}
    assert drawn == {"arm", "key_points"} | {f"obstacle/{i}" for i in ids}, (label, drawn)
    children = {t["child_frame_id"] for t in json.loads(messages["/tf"][-1].data)["transforms"]}
    assert {"base", "ee", "target"} | {f"obstacle/{i}" for i in ids} <= children, (label, children)
    print(f"{label}: {len(frames)} frames on {len(CHANNELS)} channels: ok")


def request(base, token, method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method)
    req.add_header("Authorization", f"Bearer {token}")
    if data is not None:
        req.add_header("Content-Type", "application/json")
    with urllib.request.urlopen(req) as r:
        return r.status, r.headers.get("Content-Type"), r.read()


def server(base, token):
    api = "/api/v1"
    _, _, example = request(base, token, "GET", f"{api}/examples/stress-crossing")
    body = {"scenario": json.loads(example), "mode": "lockstep"}
    status, _, created = request(base, token, "POST", f"{api}/sessions", body)
    assert status == 201, status
    sid = json.loads(created)["id"]
    # Past the history's capacity (1024), so the recording is the thinned history.
    for _ in range(3):
        request(base, token, "POST", f"{api}/sessions/{sid}/step", {"steps": 500})
    _, _, history = request(base, token, "GET", f"{api}/sessions/{sid}/history")
    history = json.loads(history)
    assert history["stride"] > 1, history["stride"]
    status, ctype, data = request(base, token, "GET", f"{api}/sessions/{sid}/recording.mcap")
    assert status == 200 and ctype == "application/octet-stream", (status, ctype)
    check(f"session {sid}", data, history["frames"])


def main(argv):
    if argv[1:2] == ["trace"]:
        with open(argv[2]) as f:
            frames = [json.loads(line) for line in f]
        with open(argv[3], "rb") as f:
            check(argv[3], f.read(), frames)
    elif argv[1:2] == ["server"]:
        server(argv[2], argv[3])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
