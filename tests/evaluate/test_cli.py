"""Command-line checks of ``evaluate pickup`` and of ``play --mode`` that fail before anything is simulated."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from confcheck import ConfigError
from legged_manip import RESOURCES_DIR, play
from legged_manip.evaluate.__main__ import main, parse_args

SHIPPED = str(RESOURCES_DIR / "policies" / "widow_go1")


def test_pickup_defaults() -> None:
    ns, cfg = parse_args(["pickup", SHIPPED])
    assert ns.baseline == "ik" and cfg.trials == 10 and cfg.gripper.tolerance == 0.05 and cfg.gripper.dwell_s == 1.0
    _, cfg = parse_args(["pickup", "--baseline", "ik", "--trials", "3", "--seed", "7", "--time-limit", "30"])
    assert (cfg.trials, cfg.seed, cfg.gripper.time_limit_s) == (3, 7, 30.0)


@pytest.mark.parametrize(("argv", "message"), [
    (["pickup", "--baseline", "none"], "nothing to evaluate"),
    (["pickup", SHIPPED, "--trials", "0"], "--trials: 0"),
    (["pickup", "no/such/run"], "run directory no/such/run does not exist"),
    (["pickup", "--baseline", "ik", "--tolerance", "-1"], r"--tolerance: -1.0 is outside the allowed range \(0.0, 1.0"),
    (["pickup", "--baseline", "ik", "--dwell", "-1"], r"--dwell: -1.0 is outside the allowed range \[0.0, 3600.0\]"),
    (["pickup", "--baseline", "ik", "--time-limit", "0"], r"--time-limit: 0.0 is outside the allowed range \(0.0,"),
    (["pickup", "--baseline", "ik", "--ik-tolerance", "2"], r"--ik-tolerance: 2.0 is outside the allowed range \(0.0,"),
    (["pickup", "--baseline", "ik", "--seed", "-3"], r"--seed: -3 is outside the allowed range \[0,"),
])
def test_pickup_bad_options(argv: list[str], message: str) -> None:
    with pytest.raises(SystemExit, match=message):
        main(argv)


def test_pickup_bad_points_row_fails_before_the_sim(tmp_path: Path) -> None:
    points = tmp_path / "points.csv"
    points.write_text("name,l,p,y\nbox,0.5,0.1,4.0\n")
    with pytest.raises(SystemExit, match=r"line 2: field 'y' = 4.0 is outside the allowed range \[-3.142, 3.142\] rad"):
        main(["pickup", "--baseline", "ik", "--points", str(points)])


def test_play_mode_is_checked() -> None:
    assert play.parse_args([SHIPPED, "--mode", "tags", "--two-tags", "--tag-latency", "0.1"]).mode == "tags"
    with pytest.raises(ConfigError, match="--mode: 'dance' must be one of"):
        play.parse_args([SHIPPED, "--mode", "dance"])
    with pytest.raises(ConfigError, match=r"tags\.noise_std"):
        play.parse_args([SHIPPED, "--mode", "tags", "--tag-noise", "-0.1"])


def test_teleop_without_a_terminal_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    """Keyboard teleoperation with no terminal on standard input (a script, CI) refuses at once instead of running
    forever."""
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO(""))
    with pytest.raises(ConfigError, match="--mode teleop reads keys from a terminal"):
        play.parse_args([SHIPPED, "--mode", "teleop"])


def test_commands_backend_and_ee_goal() -> None:
    """``evaluate commands --backend mujoco --ee-goal L P Y`` reaches the evaluation's settings; by default the run's
    backend and the home goal; a goal out of range is refused by its flag."""
    _, cfg = parse_args(["commands", SHIPPED])
    assert cfg.backend == "" and cfg.home_sphere == (0.5, 0.35, 0.0)
    _, cfg = parse_args(["commands", SHIPPED, "--backend", "mujoco", "--ee-goal", "0.6", "-0.6", "1.0"])
    assert cfg.backend == "mujoco" and cfg.home_sphere == (0.6, -0.6, 1.0)
    with pytest.raises(SystemExit, match=r"--ee-goal"):
        main(["commands", SHIPPED, "--ee-goal", "0.6", "-0.6", "9"])


def test_evaluation_env_on_the_mujoco_backend() -> None:
    """The evaluation env config takes the backend asked for, else the run's; a backend that does not exist is
    refused by name."""
    from legged_manip.evaluate.drive import evaluation_env_cfg
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    base = widow_go1_env_cfg(num_envs=4)
    assert evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0).sim.backend == "newton"
    cfg = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, backend="mujoco")
    assert cfg.sim.backend == "mujoco" and cfg.sim.num_envs == 2
    with pytest.raises(ConfigError, match="--backend: 'bullet'"):
        evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, backend="bullet")


def test_evaluation_env_keeps_each_worlds_motor_strength() -> None:
    """A run trained with motor strengths drawn at every reset is evaluated on one draw per world (the trial
    records name it); the draws themselves stay randomized."""
    import dataclasses

    from legged_manip.evaluate.drive import evaluation_env_cfg
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    base = widow_go1_env_cfg(num_envs=4)
    base = dataclasses.replace(base, randomization=dataclasses.replace(base.randomization,
                                                                       motor_strength_per_reset=True))
    randomization = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0).randomization
    assert not randomization.motor_strength_per_reset and randomization.randomize_motor_strength


def test_evaluation_ground_at_a_share_of_its_roughness() -> None:
    """``--roughness`` scales the rough ground's noise amplitude (the task's 0.15 m to 0.075 m at 0.5), one row of it
    everywhere; out of (0, 1], or on another ground, it is refused by name before anything is built."""
    from legged_manip.evaluate.commands import CommandsEvalCfg
    from legged_manip.evaluate.drive import evaluation_env_cfg
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    base = widow_go1_env_cfg(num_envs=4)
    half = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, terrain="rough", roughness=0.5).sim.terrain
    assert (half.kind, half.levels) == ("rough", 1)
    assert half.amplitude == pytest.approx(0.5 * base.sim.terrain.amplitude) == pytest.approx(0.075)
    assert evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, terrain="rough").sim.terrain.amplitude == \
        base.sim.terrain.amplitude
    with pytest.raises(ConfigError, match=r"--roughness: 0\.5 applies to --terrain rough only"):
        evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, terrain="flat", roughness=0.5)
    with pytest.raises(ConfigError, match=r"--roughness: 1\.5 must be in"):
        evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, terrain="rough", roughness=1.5)
    with pytest.raises(ConfigError, match="--roughness"):
        CommandsEvalCfg(terrain="rough", roughness=0.0)


def test_evaluation_ground_of_another_noise_seed() -> None:
    """``--terrain-seed`` gives a rough ground the run never trained on (other heights, the same statistics); the run's
    own seed by default; on flat ground, or out of range, it is refused by name."""
    import numpy as np

    from legged_manip.evaluate.commands import CommandsEvalCfg
    from legged_manip.evaluate.drive import evaluation_env_cfg
    from legged_manip.sim.terrain import fractal_heights
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    base = widow_go1_env_cfg(num_envs=4)
    own = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, terrain="rough").sim.terrain
    other = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, terrain="rough", terrain_seed=7).sim.terrain
    assert own.seed == base.sim.terrain.seed and other.seed == 7
    assert parse_args(["commands", SHIPPED, "--terrain", "rough", "--terrain-seed", "7"])[1].terrain_seed == 7
    small = {"size": (4.0, 4.0)}  # a 4 m field: the heights, quickly
    h_own = fractal_heights(dataclasses.replace(own, **small))
    h_other = fractal_heights(dataclasses.replace(other, **small))
    assert not np.allclose(h_own, h_other)
    assert abs(float(h_own.std()) - float(h_other.std())) < 0.5 * float(h_own.std())
    with pytest.raises(ConfigError, match=r"--terrain-seed: 7 applies to --terrain rough or reference only"):
        evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, terrain="flat", terrain_seed=7)
    with pytest.raises(ConfigError, match=r"--terrain-seed: -1 is outside the allowed range"):
        CommandsEvalCfg(terrain="rough", terrain_seed=-1)


def test_evaluation_env_writes_the_goal_itself() -> None:
    """A run trained with world-fixed goals is evaluated with the share off (the driver re-expresses a world goal in
    the current frame every step; the env must not move it again); the other goal settings stay the run's, and the
    travel term, which needs such goals, is off (the trials read no reward; the env would refuse it)."""
    import dataclasses

    from legged_manip.evaluate.drive import evaluation_env_cfg
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    base = widow_go1_env_cfg(num_envs=4)
    ee = dataclasses.replace(base.commands.ee, world_fixed_share=1.0, low_goal_share=0.2)
    run = dataclasses.replace(base, commands=dataclasses.replace(base.commands, ee=ee),
                              rewards=base.rewards.replace_term("standing_travel", weight=-2.0))
    cfg = evaluation_env_cfg(run, num_envs=2, device="cpu", seed=0)
    assert cfg.commands.ee.world_fixed_share == 0.0
    assert cfg.commands.ee == dataclasses.replace(ee, world_fixed_share=0.0)
    assert cfg.rewards.terms["standing_travel"].weight == 0.0
    assert cfg.rewards.terms["standing_drift"] == run.rewards.terms["standing_drift"]


def test_a_second_replay_of_a_checkpoint_keeps_the_first_recording(tmp_path) -> None:
    """The default recording of a replayed checkpoint gets a new name when one is there already."""
    args = play.parse_args([SHIPPED, "--logs-dir", str(tmp_path)])
    first = play.default_out(args)
    assert first.name.startswith("play_model_") and first.suffix == ".rrd"
    first.parent.mkdir(parents=True, exist_ok=True)
    first.write_bytes(b"x")
    second = play.default_out(args)
    assert second != first and second.name == f"{first.stem}_2.rrd"


def test_pickup_holds_named_factors_at_nominal() -> None:
    """``--nominal motor_strength`` keeps every other factor of the task's randomization and holds the motor strength
    at 1; the table's header says so; an unknown factor is refused by name before any env is built."""
    from legged_manip.evaluate.__main__ import _randomization_words
    from legged_manip.evaluate.drive import DYNAMICS_FACTORS, evaluation_env_cfg
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    _, cfg = parse_args(["pickup", SHIPPED, "--nominal", "motor_strength"])
    assert cfg.nominal == ("motor_strength",) and cfg.randomize_dynamics
    assert _randomization_words(cfg) == "dynamics randomized, motor_strength nominal"
    assert _randomization_words(parse_args(["pickup", SHIPPED])[1]) == "dynamics randomized"
    assert _randomization_words(parse_args(["pickup", SHIPPED, "--no-randomization"])[1]) == "randomization off"
    base = widow_go1_env_cfg(num_envs=4)
    held = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, nominal=cfg.nominal).randomization
    assert not held.randomize_motor_strength
    assert all(getattr(held, f"randomize_{f}") for f in DYNAMICS_FACTORS if f != "motor_strength")
    with pytest.raises(ConfigError, match=r"--nominal: 'speed' must be one of \['friction'"):
        evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, nominal=("speed",))


def test_evaluation_contact_pipeline_of_the_newton_backend() -> None:
    """``--contact-pipeline`` picks who finds the Newton backend's contacts for the evaluation (the run's by default);
    with the MuJoCo C backend, or an unknown name, it is refused by name before anything is built."""
    from legged_manip.evaluate.commands import CommandsEvalCfg
    from legged_manip.evaluate.drive import evaluation_env_cfg
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    base = widow_go1_env_cfg(num_envs=4)
    assert base.sim.backend == "newton" and base.sim.contact.pipeline == "newton"
    own = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0).sim.contact
    theirs = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, contact_pipeline="mujoco").sim.contact
    assert (own.pipeline, theirs.pipeline) == ("newton", "mujoco")
    assert theirs.nconmax_per_world == own.nconmax_per_world  # nothing else of the contact settings moves
    cfg = parse_args(["commands", SHIPPED, "--backend", "newton", "--contact-pipeline", "mujoco"])[1]
    assert cfg.contact_pipeline == "mujoco"
    assert parse_args(["commands", SHIPPED])[1].contact_pipeline == ""
    with pytest.raises(ConfigError, match=r"--contact-pipeline: 'newton' applies to the newton backend only"):
        evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, backend="mujoco", contact_pipeline="newton")
    with pytest.raises(ConfigError, match=r"--contact-pipeline: 'bullet' must be one of"):
        evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, contact_pipeline="bullet")
    with pytest.raises(ConfigError, match="--contact-pipeline"):
        CommandsEvalCfg(contact_pipeline="bullet")
