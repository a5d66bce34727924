"""The command-following evaluation: its summary by hand, its config checks, and a short run of the shipped policy."""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import pytest
import torch

from confcheck import ConfigError
from legged_manip import RESOURCES_DIR
from legged_manip.evaluate.__main__ import main, parse_args
from legged_manip.evaluate.commands import CommandsEvalCfg, commands_table, summarize

SHIPPED = str(RESOURCES_DIR / "policies" / "widow_go1")


def test_summary_by_hand() -> None:
    """Two commands x two worlds x two steps; world 3 falls after its first step."""
    v_x = torch.tensor([[0.4, 0.6, 0.0, 0.0], [0.4, 0.2, 0.0, 0.0]])
    yaw = torch.tensor([[0.0, 0.0, 0.5, 1.0], [0.0, 0.0, 0.5, 9.0]])
    valid = torch.tensor([[True, True, True, True], [True, True, True, False]])
    fell = torch.tensor([False, False, False, True])
    change = torch.tensor([[0.1, 0.3, 0.0, 0.0], [0.2, 0.2, 0.4, 5.0]])
    forward, turn = summarize([(0.5, 0.0), (0.0, 1.0)], v_x, yaw, valid, fell, change)
    # forward: v_x (0.4 + 0.6 + 0.4 + 0.2) / 4 = 0.4; both worlds average 0.4; error (0.1 + 0.1 + 0.1 + 0.3) / 4
    assert forward.v_x == pytest.approx(0.4) and forward.v_x_std == pytest.approx(0.0, abs=1e-7)
    assert forward.error == pytest.approx(0.15) and forward.standing_error == 0.5 and forward.fell == 0
    # turn: the fallen world's second step is left out: yaw (0.5 + 1.0 + 0.5) / 3, error (0.5 + 0 + 0.5) / 3
    assert turn.yaw == pytest.approx(2.0 / 3.0) and turn.error == pytest.approx(1.0 / 3.0)
    assert turn.standing_error == 1.0 and (turn.fell, turn.worlds) == (1, 2)
    # leg-action change: forward (0.1 + 0.3 + 0.2 + 0.2) / 4 = 0.2; turn (0 + 0 + 0.4) / 3, the fallen step left out
    assert forward.leg_action_change == pytest.approx(0.2) and turn.leg_action_change == pytest.approx(0.4 / 3.0)
    # body on the ground: world 0's calf at step 0 of 4 forward world-steps; world 2's trunk at both of its steps and
    # the fallen world 3's at its second (left out): 2 of 3 turn world-steps
    ground = torch.zeros(2, 4, 2, dtype=torch.bool)
    ground[0, 0, 1] = True
    ground[:, 2, 0] = True
    ground[1, 3, 0] = True
    forward, turn = summarize([(0.5, 0.0), (0.0, 1.0)], v_x, yaw, valid, fell, change, ground, ("trunk", "FL_calf"))
    assert forward.body_ground_share == pytest.approx(0.25) and forward.ground_bodies == {"FL_calf": 0.25}
    assert turn.body_ground_share == pytest.approx(2.0 / 3.0) and turn.ground_bodies == {"trunk": 0.6667}
    table = commands_table([forward, turn])
    assert "| 0.50 | +0.00 | +0.400 ± 0.000 | +0.000 | 0.150 | 0.500 | 0.200 | 25.0 % (FL_calf 25.0 %) | 0/2 |" in table
    assert math.isnan(summarize([(0.5, 0.0)], v_x[:, :2], yaw[:, :2], valid[:, :2], fell[:2])[0].leg_action_change)
    assert forward.leg_action_change_by_kind == {}  # measured as a mean over the joints: no kinds
    with pytest.raises(ValueError, match="equal groups"):
        summarize([(0.5, 0.0), (0.0, 1.0)], v_x[:, :3], yaw[:, :3], valid[:, :3], fell[:3])


def test_leg_action_change_by_joint_kind() -> None:
    """Per joint, kinds (hip, calf, hip, calf): one command, two worlds, one step. World 0 changes (0.1, 0.3, 0.1,
    0.5), world 1 (0.3, 0.1, 0.1, 0.3): hips (0.1 + 0.1 + 0.3 + 0.1) / 4 = 0.15, calves (0.3 + 0.5 + 0.1 + 0.3) / 4 =
    0.3, all joints 0.225, the mean of the per-joint means as before."""
    v_x, yaw, valid, fell = torch.zeros(1, 2), torch.zeros(1, 2), torch.ones(1, 2, dtype=torch.bool), torch.zeros(2) > 0
    change = torch.tensor([[[0.1, 0.3, 0.1, 0.5], [0.3, 0.1, 0.1, 0.3]]])
    (result,) = summarize([(0.5, 0.0)], v_x, yaw, valid, fell, change, joint_kinds=("hip", "calf", "hip", "calf"))
    assert result.leg_action_change == pytest.approx(0.225)
    assert result.leg_action_change_by_kind == pytest.approx({"hip": 0.15, "calf": 0.3})
    assert list(result.leg_action_change_by_kind) == ["hip", "calf"]
    with pytest.raises(ValueError, match="needs as many joint kinds"):
        summarize([(0.5, 0.0)], v_x, yaw, valid, fell, change, joint_kinds=("hip", "calf"))


def test_bad_settings_name_the_flag() -> None:
    with pytest.raises(ConfigError, match=r"^--command: needs at least 1"):
        CommandsEvalCfg(commands=())
    with pytest.raises(ConfigError, match=r"^--command\[0\]: expected 2 values"):
        CommandsEvalCfg(commands=((0.5, 0.0, 1.0),))
    with pytest.raises(ConfigError, match=r"^--command: \(nan, 0\.0\) is not a finite"):
        CommandsEvalCfg(commands=((math.nan, 0.0),))
    with pytest.raises(ConfigError, match=r"^--worlds"):
        CommandsEvalCfg(worlds_per_command=0)
    with pytest.raises(ConfigError, match=r"^--seconds"):
        CommandsEvalCfg(measure_s=0.0)
    with pytest.raises(ConfigError, match=r"^--ee-goal\[1\]: 9.0 is outside"):  # the goal has a flag now
        CommandsEvalCfg(home_sphere=(0.5, 9.0, 0.0))
    with pytest.raises(ConfigError, match=r"^--backend: 'bullet'"):
        CommandsEvalCfg(backend="bullet")
    _, cfg = parse_args(["commands", SHIPPED, "--command", "0.3", "0", "--command", "0", "-0.5", "--worlds", "2"])
    assert isinstance(cfg, CommandsEvalCfg)
    assert cfg.commands == ((0.3, 0.0), (0.0, -0.5)) and cfg.worlds_per_command == 2
    with pytest.raises(ConfigError, match="run_dir"):
        parse_args(["commands", "no/such/run"])


@pytest.mark.slow  # builds the simulator
def test_shipped_policy_on_two_commands(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A short run writes its table and JSON, a clip and its middle frame per command; on a zero command the robot
    stands where it is, at 0.5 m/s it walks (the shipped policy, in its MuJoCo C worlds: 0.44 m/s over these 0.4 s)."""
    from legged_manip import rendering

    monkeypatch.setattr(rendering, "RenderCfg", functools.partial(rendering.RenderCfg, width=160, height=120))
    out = main(["commands", SHIPPED, "--worlds", "1", "--seconds", "0.4", "--command", "0", "0", "--command", "0.5",
                "0", "--out", str(tmp_path), "--video", str(tmp_path / "videos")])
    names = ["command_0_vx0.00_yaw+0.00", "command_1_vx0.50_yaw+0.00"]
    files = sorted(p.name for p in (tmp_path / "videos").iterdir())
    assert files == sorted([f"{n}.{ext}" for n in names for ext in ("mp4", "png")])
    assert all((tmp_path / "videos" / f"{n}.mp4").read_bytes()[4:8] == b"ftyp" for n in names)
    assert all((tmp_path / "videos" / f"{n}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in names)
    still, forward = out["results"]
    assert (still.standing_error, forward.standing_error) == (0.0, 0.5)
    assert still.fell == forward.fell == 0
    assert abs(still.v_x) < 0.1 and abs(still.yaw) < 0.1
    assert forward.v_x > 0.2 and forward.leg_action_change > 0.05 and forward.error < forward.standing_error
    assert all(math.isfinite(r.error) for r in out["results"])
    assert all(0.0 <= r.leg_action_change < 10.0 for r in out["results"])
    saved = json.loads((tmp_path / "commands.json").read_text())
    assert [r["v_x_cmd"] for r in saved["results"]] == [0.0, 0.5]
    assert (tmp_path / "commands.md").read_text().count("\n| ") == 3  # the header row and 2 command rows


@pytest.mark.slow  # builds the simulator
def test_shipped_cpu_policy_walks_forward_in_mujoco_c(tmp_path: Path) -> None:
    """The CPU-trained policy (``resources/policies/widow_go1_cpu``), loaded from its folder as a user does, walks
    forward when asked for 0.9 m/s and stands at a zero command, in MuJoCo C worlds, none falling. A change of the
    observation layout, the action order or the checkpoint format that the folder no longer fits fails here: a
    policy that receives the wrong inputs falls or stands (``resources/runs/gpu_paper_standing``, which stands, moves
    0.000 m/s)."""
    out = main(["commands", str(RESOURCES_DIR / "policies" / "widow_go1_cpu"), "--backend", "mujoco", "--worlds", "2",
                "--seconds", "2", "--command", "0", "0", "--command", "0.9", "0", "--out", str(tmp_path)])
    still, forward = out["results"]
    assert still.fell == forward.fell == 0
    assert abs(still.v_x) < 0.05 and still.leg_action_change < 0.01
    assert forward.v_x > 0.2, f"the CPU policy moved {forward.v_x:+.3f} m/s at the 0.9 m/s command"
    assert forward.leg_action_change > 0.05 and forward.error < forward.standing_error


@pytest.mark.slow  # builds the simulator
def test_ctrl_c_while_measuring_writes_the_window_measured_so_far(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """Ctrl-C after 5 measured steps (0.1 s): the table of those steps is written, its header says so, and the exit
    status is 130; Ctrl-C while the worlds settle writes nothing."""
    from legged_manip.evaluate import commands as commands_module

    def progress_interrupted_at(measured: int) -> type:
        class InterruptedProgress(commands_module.Progress):
            seen = 0

            def update(self, done: int, note: str = "") -> bool:  # type: ignore[override]
                if note == "measuring":
                    InterruptedProgress.seen += 1
                    if InterruptedProgress.seen == measured:
                        raise KeyboardInterrupt
                return False
        return InterruptedProgress

    argv = ["commands", SHIPPED, "--worlds", "1", "--seconds", "0.4", "--command", "0", "0", "--command", "0.5", "0"]
    monkeypatch.setattr(commands_module, "Progress", progress_interrupted_at(5))
    with pytest.raises(SystemExit) as err:
        main([*argv, "--out", str(tmp_path / "part")])
    assert err.value.code == 130
    assert "after 0.10 s of the 0.4 s measurement: wrote the table" in capsys.readouterr().err
    assert "interrupted (Ctrl-C) after 0.10 s of the 0.4 s measured" in (tmp_path / "part" / "commands.md").read_text()
    saved = json.loads((tmp_path / "part" / "commands.json").read_text())
    assert [r["v_x_cmd"] for r in saved["results"]] == [0.0, 0.5] and saved["measured_s"] == pytest.approx(0.1)

    def interrupted_while_settling(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(commands_module, "_drive", interrupted_while_settling)
    with pytest.raises(SystemExit) as err:
        main([*argv, "--out", str(tmp_path / "none")])
    assert err.value.code == 130 and not (tmp_path / "none").exists()
    assert "the worlds were settling): nothing written" in capsys.readouterr().err
