"""Frames as a pandas DataFrame with the columns of `trace.csv` (docs/sim.md "trace.csv columns").

One row per Frame: `t, step, q1…q7, qd1…qd7, d_hat_<id>…, d_min, k, clearance_<id>…, ee_err_pos,
ee_err_rot, alarm, safety_state, task_scale, sigma_min, damping, rate_scale, ee_x, ee_y, ee_z,
ee_qw, ee_qx, ee_qy, ee_qz, tracking_max_error, tracking_time_off_task, tracking_time_to_recover,
tracking_off_task_since`, then for an arm with position limits (a Frame with `joint_limit`)
`joint_limit_joint, joint_limit_margin, joint_limit_held` (a null held joint is NaN). The obstacle
columns are every id met, in the order first met (an obstacle absent from a Frame is NaN there); a
null is NaN; `alarm` is a bool. The end-effector
quaternion (scalar first) is negated when its w is negative, as in `trace.csv`, so the columns are
continuous for plotting. `step` is not in `trace.csv` (there the row number is the step).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from os import PathLike
from typing import Any

from .generated.models import Frame


def _as_dict(frame: Frame | Mapping[str, Any]) -> Mapping[str, Any]:
    if isinstance(frame, Frame):
        return frame.to_dict()
    if isinstance(frame, Mapping):
        return frame
    raise TypeError(f"expected a Frame or a dict, got {type(frame).__name__}")


def _number(x: Any) -> float:
    """A cell: the value, NaN for a null."""
    return math.nan if x is None else float(x)


def _quaternion(pose: Mapping[str, Any]) -> tuple[float, float, float, float]:
    """(w, x, y, z) of a Frame pose, w ≥ 0."""
    q = pose["orientation"].get("quaternion")
    if q is None:
        raise ValueError("a Frame pose carries its orientation as a quaternion")
    w, x, y, z = (float(q[k]) for k in "wxyz")
    # `0.0 - c`, not `-c`: a zero component stays 0.0, as in trace.csv.
    return (w, x, y, z) if w >= 0 else (0.0 - w, 0.0 - x, 0.0 - y, 0.0 - z)


def frame_row(frame: Frame | Mapping[str, Any]) -> dict[str, Any]:
    """One Frame (a model or the JSON dict of a stream message or a `trace.jsonl` line) as a
    flat row with the column names of `trace.csv`."""
    f = _as_dict(frame)
    row: dict[str, Any] = {"t": float(f["t"]), "step": int(f["step"])}
    for i, q in enumerate(f["q"], 1):
        row[f"q{i}"] = float(q)
    for i, qd in enumerate(f["qdot"], 1):
        row[f"qd{i}"] = float(qd)
    for oid, d in f["d_hat"].items():
        row[f"d_hat_{oid}"] = _number(d)
    row["d_min"] = _number(f.get("d_min"))
    row["k"] = float(f["k"])
    for oid, c in f["clearance"].items():
        row[f"clearance_{oid}"] = _number(c)
    row["ee_err_pos"] = float(f["ee_error"]["position"])
    row["ee_err_rot"] = float(f["ee_error"]["rotation"])
    row["alarm"] = bool(f["alarm"])
    safety = f["safety"]
    row["safety_state"] = safety["state"]
    row["task_scale"] = float(safety["task_scale"])
    row["sigma_min"] = float(f["sigma_min"])
    row["damping"] = float(f["damping"])
    row["rate_scale"] = float(f["rate_scale"])
    for axis, x in zip("xyz", f["ee"]["position"], strict=True):
        row[f"ee_{axis}"] = float(x)
    for axis, c in zip("wxyz", _quaternion(f["ee"]), strict=True):
        row[f"ee_q{axis}"] = c
    tracking = f.get("tracking") or {}
    row["tracking_max_error"] = _number(tracking.get("max_error"))
    row["tracking_time_off_task"] = _number(tracking.get("time_off_task"))
    row["tracking_time_to_recover"] = _number(tracking.get("time_to_recover"))
    row["tracking_off_task_since"] = _number(tracking.get("off_task_since"))
    limit = f.get("joint_limit")
    if limit is not None:
        row["joint_limit_joint"] = int(limit["joint"])
        row["joint_limit_margin"] = float(limit["margin"])
        row["joint_limit_held"] = _number(limit.get("held"))
    return row


def _column_order(rows: list[dict[str, Any]]) -> list[str]:
    """trace.csv's order, with every obstacle met: its d̂ columns after the joint rates, its
    clearance columns after `k`."""
    seen: dict[str, None] = {}
    for row in rows:
        seen.update(dict.fromkeys(row))
    head = ["t", "step", *(f"q{i}" for i in range(1, 8)), *(f"qd{i}" for i in range(1, 8))]
    d_hat = [c for c in seen if c.startswith("d_hat_")]
    clearance = [c for c in seen if c.startswith("clearance_")]
    fixed = set(head) | set(d_hat) | set(clearance) | {"d_min", "k"}
    tail = [c for c in seen if c not in fixed]
    return [c for c in head if c in seen] + d_hat + ["d_min", "k"] + clearance + tail


def frames_to_dataframe(frames: Iterable[Frame | Mapping[str, Any]]):
    """A pandas DataFrame of these Frames, one row each, with the columns of `trace.csv` (and
    `step`). Frames may be models (from `Client.step`, `Client.stream`, `Client.history`) or
    JSON dicts (stream messages' `frame`, `trace.jsonl` lines)."""
    import pandas as pd

    rows = [frame_row(f) for f in frames]
    if not rows:
        return pd.DataFrame(columns=_column_order([frame_row(_EMPTY_FRAME)]))
    return pd.DataFrame(rows, columns=_column_order(rows))


def read_jsonl(path: str | PathLike[str]):
    """A `trace.jsonl` (written by `nullspace simulate`) as the DataFrame of
    `frames_to_dataframe`, read line by line: faster than `pandas.read_json(lines=True)`, whose
    columns would hold the nested objects."""
    with open(path, encoding="utf-8") as lines:
        return frames_to_dataframe(json.loads(line) for line in lines if line.strip())


#: A Frame without obstacles, for the columns of an empty DataFrame.
_EMPTY_FRAME: dict[str, Any] = {
    "t": 0.0,
    "step": 0,
    "q": [0.0] * 7,
    "qdot": [0.0] * 7,
    "d_hat": {},
    "d_min": None,
    "k": 0.0,
    "clearance": {},
    "ee_error": {"position": 0.0, "rotation": 0.0},
    "alarm": False,
    "safety": {"state": "ok", "task_scale": 1.0},
    "sigma_min": 0.0,
    "damping": 0.0,
    "rate_scale": 1.0,
    "ee": {"position": [0.0] * 3, "orientation": {"quaternion": {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}}},
    "tracking": {},
}
