"""Where evaluations write (never into the repository's shipped folders), quiet consoles, and missing run folders."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from legged_manip import LOGS_DIR, REPO_ROOT, RESOURCES_DIR, export, play, runs
from legged_manip.evaluate.__main__ import main
from legged_manip.robot import get_robot

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

SHIPPED = RESOURCES_DIR / "policies" / "widow_go1"
MODEL_PRINTOUT = ("Actor Model", "Critic Model", "MLP", "Resolved observation sets")
"""Lines of rsl-rl's printout of the networks."""


def _resources_status() -> str:
    """``git status --porcelain resources/``: empty in a clean checkout (compared before and after, so that
    unrelated edits in a working copy do not count)."""
    return runs.git(["status", "--porcelain", "resources/"])


def assert_quiet(console: str) -> None:
    """No line of rsl-rl's model printout in ``console``."""
    for needle in MODEL_PRINTOUT:
        assert needle not in console, needle


def test_outputs_dir_rule(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Runs of one's own are written into; a folder of the repository outside logs/ maps under
    ``<logs-dir>/evaluations/`` by its path in the repository; nothing is created."""
    mine = LOGS_DIR / "widow_go1" / "2026-01-01_00-00-00_x"
    assert runs.outputs_dir(mine) == mine
    assert runs.outputs_dir(tmp_path / "run") == tmp_path / "run"  # outside the repository
    assert runs.outputs_dir(SHIPPED) == LOGS_DIR / "evaluations" / "resources" / "policies" / "widow_go1"
    assert runs.outputs_dir(SHIPPED, tmp_path) == tmp_path / "evaluations" / "resources" / "policies" / "widow_go1"
    monkeypatch.chdir(REPO_ROOT)
    assert runs.outputs_dir("resources/policies/widow_go1", tmp_path) == runs.outputs_dir(SHIPPED, tmp_path)
    assert runs.outputs_dir("logs/widow_go1/run") == Path("logs/widow_go1/run")  # as given
    inside = REPO_ROOT / "my_logs" / "run"
    assert runs.outputs_dir(inside, REPO_ROOT / "my_logs") == inside  # under --logs-dir
    assert not (tmp_path / "evaluations").exists()


def test_missing_run_folder_says_so(tmp_path: Path) -> None:
    """A run folder that does not exist is named as missing; an existing folder without the configs keeps the
    'not a run directory' message."""
    missing = str(tmp_path / "no" / "such" / "dir")
    for entry, argv in ((play.main, [missing]), (main, ["commands", missing]), (main, ["pickup", missing]),
                        (export.main, [missing])):
        with pytest.raises(SystemExit) as err:
            entry(argv)
        assert "does not exist" in str(err.value.code) and missing in str(err.value.code), (argv, err.value.code)
        assert "not a run directory" not in str(err.value.code)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        runs.load_run_args(Path(missing))
    for entry, argv in ((play.main, [str(tmp_path)]), (main, ["commands", str(tmp_path)]),
                        (export.main, [str(tmp_path)])):
        with pytest.raises(SystemExit, match="is not a run directory"):
            entry(argv)


def test_commands_on_the_shipped_policy_write_under_logs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The shortest ``evaluate commands`` of the shipped policy leaves its folder as committed, writes under
    ``<logs-dir>/evaluations/``, prints the folder and no model printout."""
    before = _resources_status()
    out = main(["commands", str(SHIPPED), "--worlds", "1", "--seconds", "0.2", "--command", "0", "0",
                "--logs-dir", str(tmp_path)])
    expected = tmp_path / "evaluations" / "resources" / "policies" / "widow_go1" / "commands"
    assert Path(out["out"]) == expected
    assert (expected / "commands.json").is_file() and (expected / "commands.md").is_file()
    assert _resources_status() == before
    console = capsys.readouterr().out
    assert f"output folder: {expected}" in console
    assert_quiet(console)


def test_commands_with_other_settings_keep_both_tables() -> None:
    """The default goal's table and an ``--ee-goal`` one (or another ground, backend, latent, seed) go to different
    folders: no table overwrites another made with other settings."""
    from legged_manip.evaluate.__main__ import commands_folder_name
    from legged_manip.evaluate.commands import CommandsEvalCfg

    assert commands_folder_name(CommandsEvalCfg(), "newton") == "commands"
    assert commands_folder_name(CommandsEvalCfg(backend="newton"), "newton") == "commands"
    side = CommandsEvalCfg(home_sphere=(0.6, -0.6, 1.0))
    assert commands_folder_name(side, "newton") == "commands_ee+0.60_-0.60_+1.00"
    assert commands_folder_name(CommandsEvalCfg(backend="mujoco", terrain="rough", seed=3), "newton") == \
        "commands_mujoco_rough_seed3"
    assert commands_folder_name(CommandsEvalCfg(terrain="rough", roughness=0.5), "newton") == "commands_rough_x0.5"
    assert commands_folder_name(CommandsEvalCfg(terrain="rough", terrain_seed=7), "mujoco") == "commands_rough_ground7"
    # the contact pipeline: another than the run's gets its suffix, the run's own none
    other = CommandsEvalCfg(backend="newton", terrain="rough", contact_pipeline="mujoco")
    assert commands_folder_name(other, "mujoco") == "commands_newton_mujococontacts_rough"
    assert commands_folder_name(other, "newton", run_pipeline="mujoco") == "commands_rough"
    # the latent: phi's and mu's tables of one run side by side; the run's own default adds nothing
    assert commands_folder_name(CommandsEvalCfg(), "mujoco", "mu") == "commands_mu"
    assert commands_folder_name(CommandsEvalCfg(), "mujoco", "phi") == "commands"
    assert commands_folder_name(CommandsEvalCfg(), "mujoco", "mu", run_latent="mu") == "commands"
    assert commands_folder_name(CommandsEvalCfg(), "mujoco", "phi", run_latent="mu") == "commands_phi"


def test_pickup_on_the_shipped_policy_writes_under_logs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """One point, one short trial of the policy: the results go under ``<logs-dir>/evaluations/``, quietly;
    ``--verbose`` shows the model printout."""
    points = tmp_path / "points.csv"
    points.write_text("name,l,p,y\nfront,0.55,-0.3,0.0\n")
    before = _resources_status()
    out = main(["pickup", str(SHIPPED), "--baseline", "none", "--points", str(points), "--trials", "1",
                "--time-limit", "0.1", "--logs-dir", str(tmp_path / "logs"), "--verbose"])
    expected = tmp_path / "logs" / "evaluations" / "resources" / "policies" / "widow_go1" / "pickup"
    assert Path(out["out"]) == expected
    for name in ("trials.jsonl", "table.md", "config.json"):
        assert (expected / name).is_file(), name
    assert _resources_status() == before
    (record,) = [json.loads(line) for line in (expected / "trials.jsonl").read_text().splitlines()]
    strengths = record["motor_strength"]  # the trial's draw, joint by joint, to tell which weak joint failed it
    assert tuple(strengths) == get_robot("widow_go1").actuated_joints
    assert all(0.7 <= v <= 1.3 for v in strengths.values()) and len(set(strengths.values())) > 1
    assert tuple(record["closest_arm_action"]) == get_robot("widow_go1").arm_joints  # the arm at its closest approach
    assert all(-1.0 <= a <= 1.0 for a in record["closest_arm_action"].values())  # the tanh heads' range
    assert abs(record["closest_base_pitch_rad"]) < 0.5
    assert 0.0 <= record["longest_on_goal_s"] <= 0.1  # a hold within the trial's 0.1 s
    console = capsys.readouterr().out
    assert f"output folder: {expected}" in console and "Actor Model" in console  # --verbose
    explicit = tmp_path / "explicit"
    out = main(["pickup", str(SHIPPED), "--baseline", "none", "--points", str(points), "--trials", "1",
                "--time-limit", "0.1", "--out", str(explicit)])
    assert Path(out["out"]) == explicit and (explicit / "table.md").is_file()  # --out wins
    assert_quiet(capsys.readouterr().out)
