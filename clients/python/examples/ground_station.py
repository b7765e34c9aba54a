"""A ground station's loop against a live nullspace server.

The stress-crossing example (its sphere passes through the upper arm unless the arm avoids it),
with one change: the server is not told how the sphere moves. The station "measures" the sphere
every 0.5 s (here: the straight line the example gives it) and reports each pose with
`patch_obstacle`, from which the server estimates its twist; it steps the lockstep session 0.5 s at
a time, reads the Frames from the WebSocket stream, and at the end puts them into a pandas
DataFrame with the columns of `trace.csv`.

    pip install ./clients/python
    nullspace serve --no-demo &                      # or any running server
    python clients/python/examples/ground_station.py [BASE_URL] [--token TOKEN] [--csv FILE]

Prints the least clearance to the sphere and the time in each safety state; exits 1 if the arm
touched the sphere.
"""

import argparse
import asyncio
import sys

import numpy as np

import nullspace

#: Simulated time, s: the crossing is at about 107-112 s.
DURATION_S = 120.0
#: Between two measurements (and two steps of the session), s.
REPORT_EVERY_S = 0.5


async def run(client: nullspace.Client, csv: str | None) -> int:
    scenario = client.example("stress-crossing")
    scenario["duration"] = DURATION_S
    sphere = next(o for o in scenario["obstacles"] if o["id"] == "sphere")
    # What the station will measure: the sphere's start and its (to the server, unknown) velocity.
    p0 = np.array(sphere["pose"]["position"])
    v = np.array(sphere["motion"]["linear"])
    sphere["motion"] = {"type": "static"}

    session = client.create_session(scenario, mode="lockstep")
    sid = str(session.id)
    dt = session.scenario.planner.dt
    ticks = round(REPORT_EVERY_S / dt)
    frames = []
    try:
        async with client.subscribe(sid) as stream:
            t = 0.0
            while t + REPORT_EVERY_S <= DURATION_S:
                # Step in a thread: the stream keeps reading meanwhile.
                last = await asyncio.to_thread(client.step, sid, ticks)
                async for frame in stream:
                    frames.append(frame)
                    if frame.step >= last.step:
                        break
                t = last.t + dt
                measured = p0 + v * t
                client.patch_obstacle(sid, "sphere", pose={"position": measured.tolist()}, t=t)
            events = [e["event"] for e in stream.events]
    finally:
        client.delete_session(sid)

    df = nullspace.frames_to_dataframe(frames)
    if csv:
        df.to_csv(csv, index=False)
    least = df.loc[df["clearance_sphere"].idxmin()]
    print(f"{len(df)} Frames streamed ({stream.missed} skipped while stepping), {len(events)} events")
    print(f"least clearance to the sphere: {least.clearance_sphere:.3f} m at t = {least.t:.2f} s")
    print("Frames per safety state:", df["safety_state"].value_counts().to_dict())
    print(f"end-effector at ({df.ee_x.iloc[-1]:.3f}, {df.ee_y.iloc[-1]:.3f}, {df.ee_z.iloc[-1]:.3f}) m")
    return 0 if df["clearance_sphere"].min() > 0 else 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base_url", nargs="?", default="http://127.0.0.1:8080")
    parser.add_argument("--token", help="the server's bearer token, if it has one")
    parser.add_argument("--csv", help="also write the Frames as CSV here")
    args = parser.parse_args()
    client = nullspace.Client(args.base_url, token=args.token)
    try:
        return asyncio.run(run(client, args.csv))
    except nullspace.ApiError as e:
        print(f"the server refused: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
