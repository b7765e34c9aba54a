"""frame_row on hand-made Frames: no server needed."""

import math

import nullspace


def frame(w, x, y, z, **extra):
    f = {
        "t": 0.5,
        "step": 50,
        "q": [0.1] * 7,
        "qdot": [0.0] * 7,
        "d_hat": {"a": 3.0},
        "d_min": 3.0,
        "k": 0.0,
        "clearance": {"a": 1.5},
        "ee_error": {"position": 0.0, "rotation": 0.0},
        "alarm": False,
        "safety": {"state": "avoiding", "task_scale": 0.5},
        "sigma_min": 0.6,
        "damping": 0.0,
        "rate_scale": 1.0,
        "ee": {"position": [1.0, 2.0, 3.0], "orientation": {"quaternion": {"w": w, "x": x, "y": y, "z": z}}},
        "tracking": {"max_error": 0.1, "time_off_task": 0.0, "time_to_recover": None, "off_task_since": None},
    }
    f.update(extra)
    return f


def test_the_quaternion_is_signed_so_that_w_is_not_negative():
    row = nullspace.frame_row(frame(-0.5, 0.5, 0.0, -0.7071067811865476))
    assert [row[f"ee_q{c}"] for c in "wxyz"] == [0.5, -0.5, 0.0, 0.7071067811865476]
    # A zero component stays +0.0, as in trace.csv (never -0.0).
    assert math.copysign(1.0, row["ee_qy"]) == 1.0
    row = nullspace.frame_row(frame(0.5, 0.5, 0.5, 0.5))
    assert [row[f"ee_q{c}"] for c in "wxyz"] == [0.5] * 4


def test_nulls_are_nan_and_obstacles_met_later_get_their_columns():
    df = nullspace.frames_to_dataframe(
        [frame(1.0, 0.0, 0.0, 0.0, d_min=None), frame(1.0, 0.0, 0.0, 0.0, d_hat={"a": 2.0, "b": 1.0})]
    )
    assert math.isnan(df["d_min"][0]) and df["d_min"][1] == 3.0
    assert math.isnan(df["d_hat_b"][0]) and df["d_hat_b"][1] == 1.0
    assert math.isnan(df["tracking_time_to_recover"][0])
    columns = list(df.columns)
    assert columns.index("d_hat_b") < columns.index("d_min") < columns.index("clearance_a")
    assert df["safety_state"].tolist() == ["avoiding", "avoiding"]


def test_joint_limit_columns_come_only_with_limits():
    limited = frame(1.0, 0.0, 0.0, 0.0, joint_limit={"joint": 2, "margin": 0.25, "held": None})
    row = nullspace.frame_row(limited)
    assert row["joint_limit_joint"] == 2 and row["joint_limit_margin"] == 0.25
    assert math.isnan(row["joint_limit_held"])
    held = nullspace.frame_row(frame(1.0, 0.0, 0.0, 0.0, joint_limit={"joint": 2, "margin": 0.0, "held": 2}))
    assert held["joint_limit_held"] == 2.0
    assert "joint_limit_margin" not in nullspace.frame_row(frame(1.0, 0.0, 0.0, 0.0))
    df = nullspace.frames_to_dataframe([limited])
    assert list(df.columns)[-3:] == ["joint_limit_joint", "joint_limit_margin", "joint_limit_held"]
