"""Stock roslibpy against the rosbridge v2 subset of a live server (docs/rosbridge.md).

Usage: rosbridge_check.py HOST:PORT TOKEN. A realtime session of the stress example plays; the
checks: its topics are listed with their types; JointState, PoseStamped, Float64 and String
messages arrive and hold what the session's Frames hold; throttle_rate thins a subscription; a
PoseStamped published to an obstacle's pose topic moves that obstacle (read back over REST);
refusals come back as rosbridge status messages naming what is wrong.
"""

import asyncio
import json
import math
import sys
import threading
import time
import urllib.request
from pathlib import Path

import roslibpy
import websockets

addr, token = sys.argv[1], sys.argv[2]
base = f"http://{addr}/api/v1"
url = f"ws://{addr}/api/v1/rosbridge"
auth = {"Authorization": f"Bearer {token}"}


def rest(method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method, headers={**auth, "Content-Type": "application/json"})
    with urllib.request.urlopen(req) as r:
        return json.loads(r.read() or b"null")


example = json.loads(Path("api/examples/stress-crossing.json").read_text())
session = rest("POST", "/sessions", {"scenario": example, "mode": "realtime"})
sid = session["id"]
obstacle = example["obstacles"][0]["id"]
prefix = f"/nullspace/{sid}"

ros = roslibpy.Ros(url, headers=auth)
ros.run(timeout=10)
assert ros.is_connected

# Topics, with their types.
topics = ros.get_topics()
want = {
    f"{prefix}/joint_states": "sensor_msgs/msg/JointState",
    f"{prefix}/ee_pose": "geometry_msgs/msg/PoseStamped",
    f"{prefix}/target_pose": "geometry_msgs/msg/PoseStamped",
    f"{prefix}/d_min": "std_msgs/msg/Float64",
    f"{prefix}/safety": "std_msgs/msg/String",
    f"{prefix}/obstacles/{obstacle}/pose": "geometry_msgs/msg/PoseStamped",
    f"{prefix}/obstacles/{obstacle}/d_hat": "std_msgs/msg/Float64",
    f"{prefix}/obstacles/{obstacle}/clearance": "std_msgs/msg/Float64",
}
for topic, ty in want.items():
    assert topic in topics, (topic, topics)
    assert ros.get_topic_type(topic) == ty, topic

# Every kind of topic arrives.
received = {t: [] for t in want}
lock = threading.Lock()
subs = []
for topic, ty in want.items():
    sub = roslibpy.Topic(ros, topic, ty)
    sub.subscribe(lambda m, t=topic: (lock.acquire(), received[t].append(m), lock.release()))
    subs.append(sub)
slow = roslibpy.Topic(ros, f"{prefix}/joint_states", "sensor_msgs/msg/JointState", throttle_rate=500)
time.sleep(2.0)
with lock:
    counts = {t: len(v) for t, v in received.items()}
print("messages in 2 s:", {t.removeprefix(prefix): n for t, n in counts.items()})
for topic, n in counts.items():
    assert n >= 20, (topic, n)  # the session ticks at 100 Hz

js = received[f"{prefix}/joint_states"]
assert all(m["name"] == [f"q{i}" for i in range(1, 8)] for m in js)
assert all(len(m["position"]) == 7 and len(m["velocity"]) == 7 for m in js)
stamps = [m["header"]["stamp"]["sec"] + m["header"]["stamp"]["nanosec"] * 1e-9 for m in js]
assert stamps == sorted(stamps) and stamps[-1] > stamps[0], stamps[:5]
ee = received[f"{prefix}/ee_pose"][-1]["pose"]
q = ee["orientation"]
assert abs(math.sqrt(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2) - 1) < 1e-9
assert received[f"{prefix}/safety"][-1]["data"] in ("ok", "avoiding", "decelerating", "halted", "collision")
assert received[f"{prefix}/obstacles/{obstacle}/clearance"][-1]["data"] > 0

# throttle_rate: at most one message per 500 ms (the other subscriptions gone first: a topic's
# subscriptions share its messages at the least of their rates).
for sub in subs:
    sub.unsubscribe()
time.sleep(0.2)
slow_got = []
slow.subscribe(lambda m: slow_got.append(m))
time.sleep(2.1)
slow.unsubscribe()
print("throttled to 500 ms: ", len(slow_got), "in 2.1 s")
assert 2 <= len(slow_got) <= 6, len(slow_got)

# A published PoseStamped moves the obstacle, as PATCH does.
pose_topic = roslibpy.Topic(ros, f"{prefix}/obstacles/{obstacle}/pose", "geometry_msgs/msg/PoseStamped")
pose_topic.advertise()
target = {"x": 4.0, "y": -3.0, "z": 2.5}
pose_topic.publish(roslibpy.Message({
    "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "world"},
    "pose": {"position": target, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
}))
for _ in range(100):
    s = rest("GET", f"/sessions/{sid}")
    spec = next(o for o in s["scenario"]["obstacles"] if o["id"] == obstacle)
    if spec["pose"]["position"] == [target["x"], target["y"], target["z"]]:
        break
    time.sleep(0.05)
else:
    raise AssertionError(f"the obstacle did not move: {spec['pose']}")
print("obstacle moved by a published PoseStamped:", spec["pose"]["position"])
# ... and the obstacle's pose topic says so at the next frame.
seen = []
watch = roslibpy.Topic(ros, f"{prefix}/obstacles/{obstacle}/pose", "geometry_msgs/msg/PoseStamped")
watch.subscribe(lambda m: seen.append(m))
for _ in range(100):
    if seen:
        break
    time.sleep(0.05)
p = seen[0]["pose"]["position"]
assert math.dist((p["x"], p["y"], p["z"]), (target["x"], target["y"], target["z"])) < 0.5, p
watch.unsubscribe()
ros.terminate()


# Refusals, read on a plain WebSocket (roslibpy does not surface status messages).
async def refusals():
    async with websockets.connect(url, additional_headers=auth) as ws:
        async def ask(msg):
            await ws.send(json.dumps(msg))
            return json.loads(await asyncio.wait_for(ws.recv(), 5))

        cases = [
            ({"op": "subscribe", "id": "a", "topic": "/tf"}, "no topic"),
            ({"op": "subscribe", "id": "b", "topic": f"{prefix}/ee_pose", "type": "sensor_msgs/msg/JointState"}, "is of type"),
            ({"op": "advertise", "id": "c", "topic": f"{prefix}/joint_states", "type": "sensor_msgs/msg/JointState"}, "published by the server"),
            ({"op": "publish", "id": "d", "topic": f"{prefix}/obstacles/{obstacle}/pose",
              "msg": {"pose": {"position": {"x": 0, "y": 0, "z": 0}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 0}}}}, "quaternion"),
            ({"op": "publish", "id": "e", "topic": f"{prefix}/obstacles/nope/pose",
              "msg": {"pose": {"position": {"x": 0, "y": 0, "z": 0}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}}}, "no obstacle"),
            ({"op": "fly", "id": "f"}, "not supported"),
        ]
        for msg, says in cases:
            answer = await ask(msg)
            assert answer["op"] == "status" and answer["level"] == "error", answer
            assert answer["id"] == msg["id"] and says in answer["msg"], (says, answer)
        await ws.send("not json")
        answer = json.loads(await asyncio.wait_for(ws.recv(), 5))
        assert answer["op"] == "status", answer
        print("refusals answered with status messages:", len(cases) + 1)

    # Without the token, the upgrade is refused.
    try:
        async with websockets.connect(url):
            raise AssertionError("connected without the token")
    except websockets.exceptions.InvalidStatus as e:
        assert e.response.status_code == 401, e


asyncio.run(refusals())
rest("DELETE", f"/sessions/{sid}")
print("rosbridge: roslibpy checks passed")
