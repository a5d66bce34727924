"""Goal points (Table 3, points files) and the Markdown table."""

from __future__ import annotations

from pathlib import Path

import pytest

from confcheck import ConfigError
from legged_manip.evaluate.points import TABLE3_POINTS, read_points
from legged_manip.evaluate.report import pickup_table, strength_table, summarize


def test_table3_points() -> None:
    easy = [p.sphere for p in TABLE3_POINTS if p.difficulty == "easy"]
    hard = [p.sphere for p in TABLE3_POINTS if p.difficulty == "hard"]
    assert easy == [(0.62, -1.27, -1.11), (0.57, -1.16, 0.55), (0.58, -1.14, 1.78)]
    assert hard == [(0.72, -0.51, 0.34), (0.55, -0.75, -0.43), (0.56, -0.73, 0.5), (0.45, -0.74, 1.80),
                    (0.45, -0.76, -1.8)]


def test_read_points_file(tmp_path: Path) -> None:
    path = tmp_path / "points.csv"
    path.write_text("# my points\nname,difficulty,l,p,y\nshelf,hard,0.6,-0.2,0.0\n\n,,0.5,0.1,-1.0\n")
    points = read_points(path)
    assert [p.name for p in points] == ["shelf", "point_2"]
    assert [p.difficulty for p in points] == ["hard", "points"]
    assert points[1].sphere == (0.5, 0.1, -1.0)


@pytest.mark.parametrize(("text", "message"), [
    ("l,p,y\n0.5,2.0,0.0\n", r"line 2: field 'p' = 2.0 is outside the allowed range \[-1.571, 1.571\] rad"),
    ("l,p,y\n0.5,0.0,abc\n", r"line 2: field 'y' = 'abc' is not a number \(allowed range \[-3.142, 3.142\] rad\)"),
    ("l,p,y\n0.01,0.0,0.0\n", r"field 'l' = 0.01 is outside the allowed range \[0.05, 1.5\] m"),
    ("l,p\n0.5,0.0\n", r"lacks the column\(s\) \['y'\]"),
    ("l,p,y\n0.5,0.0\n", r"line 2: 2 fields, the header has 3"),
    ("l,p,y\n", "no points"),
])
def test_bad_points_file_names_the_field(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        read_points(path)


def _record(system: str, difficulty: str, point: tuple[float, float, float], success: bool, ttc: float | None,
            collision: bool, ik: bool | None) -> dict:
    return {"system": system, "difficulty": difficulty, "point": list(point), "success": success, "ttc_s": ttc,
            "self_collision": collision, "ik_failure": ik}


def test_summary_and_table() -> None:
    a, b = (0.62, -1.27, -1.11), (0.72, -0.51, 0.34)
    records = [
        # easy: policy 2 of 3 succeed (TTC 4 s and 6 s: mean 5.0 s), no collision
        _record("policy", "easy", a, True, 4.0, False, None),
        _record("policy", "easy", a, True, 6.0, False, None),
        _record("policy", "easy", a, False, None, False, None),
        # easy: baseline 1 of 3 (17 s), one IK failure, two collisions
        _record("ik", "easy", a, True, 17.0, True, False),
        _record("ik", "easy", a, False, None, True, True),
        _record("ik", "easy", a, False, None, False, False),
        # hard: one trial each, nobody succeeds
        _record("policy", "hard", b, False, None, False, None),
        _record("ik", "hard", b, False, None, True, False),
    ]
    # Base travel on the easy policy trials only: medians 0.5 m and 0.2 rad (one record without it is skipped)
    for r, travel, turn in zip(records[:3], (0.2, 0.8, None), (0.1, 0.3, None), strict=True):
        r.update(base_travel_m=travel, base_yaw_change_rad=turn)
    s = summarize(records[3:6])
    assert s["success_rate"] == pytest.approx(1 / 3)
    assert s["ttc_s"] == pytest.approx(17.0)
    assert s["ik_failure_rate"] == pytest.approx(1 / 3)
    assert s["self_collision_rate"] == pytest.approx(2 / 3)
    assert summarize(records[:3])["ik_failure_rate"] is None
    assert summarize(records[:3])["base_travel_m"] == pytest.approx(0.5)
    assert summarize(records[:3])["base_yaw_change_rad"] == pytest.approx(0.2)
    assert s["base_travel_m"] is None
    lines = pickup_table(records).splitlines()
    assert lines[2] == "| *Easy tasks (1 point, 3 trials each)* | | | | | | |"
    assert lines[3] == "| Unified policy (ours) | (0.62, -1.27, -1.11) | 0.67 | 5.0 s | - | 0.00 | 0.50 m, 0.20 rad |"
    assert lines[4] == "| Legs + IK (baseline) |  | 0.33 | 17.0 s | 0.33 | 0.67 | - |"
    assert lines[5] == "| *Hard tasks (1 point, 1 trial each)* | | | | | | |"
    assert lines[6] == "| Unified policy (ours) | (0.72, -0.51, 0.34) | 0.00 | - | - | 0.00 | - |"
    assert lines[7] == "| Legs + IK (baseline) |  | 0.00 | - | 0.00 | 1.00 | - |"


def test_strength_table_counts_successes_per_slice_of_the_draw() -> None:
    """Four ground trials drawn 0.7, 0.8 (weak) and 1.2, 1.3 (strong) at the shoulder, 1.0 at the elbow: the drawn
    range 0.7-1.3 in three slices of 0.2; the weak shoulders fail, the strong succeed; the elbow's 1.0 counts in the
    middle slice; the IK system's record is left out; records without draws, or all at one value, give no table."""
    def trial(system: str, shoulder: float, success: bool) -> dict:
        return {"system": system, "difficulty": "easy", "success": success,
                "motor_strength": {"shoulder": shoulder, "elbow": 1.0}}

    records = [trial("policy", 0.7, False), trial("policy", 0.8, False), trial("policy", 1.2, True),
               trial("policy", 1.3, True), trial("ik", 0.7, True)]
    lines = strength_table(records).splitlines()
    assert lines[0] == "| joint | easy: [0.70, 0.90) | easy: [0.90, 1.10) | easy: [1.10, 1.30] |"
    assert lines[2] == "| shoulder | 0/2 | 0/0 | 2/2 |"
    assert lines[3] == "| elbow | 0/0 | 2/4 | 0/0 |"
    assert strength_table([{k: v for k, v in r.items() if k != "motor_strength"} for r in records]) == ""
    assert strength_table([trial("policy", 1.0, True)]) == ""  # one value throughout: not randomized, no slices
