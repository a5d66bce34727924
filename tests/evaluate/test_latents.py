"""Deployment with phi against mu: the episode means and gap by hand, the flag checks, a short run of the shipped
policy with each latent."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
import torch

from confcheck import ConfigError
from legged_manip import RESOURCES_DIR
from legged_manip.evaluate.__main__ import main, parse_args
from legged_manip.evaluate.latents import LatentResult, LatentsEvalCfg, episode_means, latent_gaps, latents_table

SHIPPED = str(RESOURCES_DIR / "policies" / "widow_go1")


def test_episode_means_by_hand() -> None:
    """Two episodes: 10 steps with a velocity-error sum of 5 and EE sum of 1 m; 40 steps, 8 and 2 m (timed out)."""
    m = episode_means(torch.tensor([5.0, 8.0]), torch.tensor([1.0, 2.0]), torch.tensor([10.0, 40.0]),
                      torch.tensor([False, True]))
    assert m["vel_error_per_step"] == pytest.approx((0.5 + 0.2) / 2)
    assert m["ee_error_cm"] == pytest.approx((10.0 + 5.0) / 2)
    assert m["episode_steps"] == pytest.approx(25.0) and m["timed_out"] == pytest.approx(0.5)


def _result(run: str, mode: str, latent: str, vel: float, ee: float, steps: float, out: float) -> LatentResult:
    return LatentResult(run=run, mode=mode, latent=latent, episodes=4, vel_error_per_step=vel, ee_error_cm=ee,
                        episode_steps=steps, timed_out=out, max_steps=1000)


def test_gap_is_phi_minus_mu_and_an_expert_has_none() -> None:
    results = [_result("a", "roa", "phi", 0.5, 12.0, 900.0, 0.75), _result("a", "roa", "mu", 0.4, 10.0, 950.0, 1.0),
               _result("b", "expert", "mu", 0.3, 9.0, 1000.0, 1.0)]
    (gap,) = latent_gaps(results)
    assert gap["run"] == "a" and gap["mode"] == "roa"
    assert gap["vel_error_per_step"] == pytest.approx(0.1) and gap["ee_error_cm"] == pytest.approx(2.0)
    assert gap["episode_steps"] == pytest.approx(-50.0) and gap["timed_out"] == pytest.approx(-0.25)
    table = latents_table(results)
    assert "| a | roa | phi | 0.500 | 12.0 | 900 / 1000 | 75 % |" in table
    assert "| b | expert | mu | 0.300 | 9.0 | 1000 / 1000 | 100 % |" in table
    assert "| a | roa | +0.100 | +2.0 | -50 | -25 % |" in table


def test_bad_settings_name_the_flag() -> None:
    with pytest.raises(ConfigError, match=r"^--worlds"):
        LatentsEvalCfg(worlds=0)
    with pytest.raises(ConfigError, match=r"^--seconds"):
        LatentsEvalCfg(seconds=0.0)
    with pytest.raises(ConfigError, match="run_dir"):
        parse_args(["latents", SHIPPED, "no/such/run"])
    ns, cfg = parse_args(["latents", SHIPPED, SHIPPED, "--worlds", "3", "--seconds", "2"])
    assert isinstance(cfg, LatentsEvalCfg) and (cfg.worlds, cfg.seconds) == (3, 2.0)
    assert ns.run_dirs == [SHIPPED, SHIPPED]
    with pytest.raises(SystemExit):  # argparse refuses a latent that does not exist
        parse_args(["commands", SHIPPED, "--latent", "psi"])


@pytest.mark.slow  # builds the simulator
def test_shipped_policy_with_each_latent(tmp_path: Path) -> None:
    """One short episode per world and latent: both rows and the gap row are written, each episode timed out."""
    out = main(["latents", SHIPPED, "--worlds", "2", "--seconds", "0.3", "--out", str(tmp_path)])
    phi, mu = out["results"]
    assert (phi.latent, mu.latent) == ("phi", "mu") and phi.mode == "roa"
    for r in (phi, mu):
        assert r.episodes == 2 and r.max_steps == 15
        assert r.episode_steps == pytest.approx(15.0) and r.timed_out == 1.0  # 0.3 s, nobody falls so soon
        assert 0.0 <= r.vel_error_per_step < 5.0 and 0.0 < r.ee_error_cm < 200.0
    saved = json.loads((tmp_path / "latents.json").read_text())
    assert [r["latent"] for r in saved["results"]] == ["phi", "mu"] and len(saved["gaps"]) == 1
    assert "latent from mu" in (tmp_path / "latents.md").read_text()


@pytest.mark.slow  # trains one tiny iteration
def test_an_expert_run_has_the_mu_row_only_and_refuses_phi(tmp_path: Path) -> None:
    """An expert-mode run has no phi: ``latents`` gives it the mu row and no gap, ``--latent phi`` is refused by
    name, and its default latent is mu."""
    from legged_manip import train
    from legged_manip.policies import load_policy
    from legged_manip.runs import load_run_args
    from legged_manip.tasks.registry import make_env

    run = train.main(["widow_go1", "--preset", "cpu", "--env.sim.num-envs", "2", "--agent.num-steps-per-env", "4",
                      "--agent.max-iterations", "1", "--agent.algorithm.mode", "expert", "--no-plot",
                      "--run-dir", str(tmp_path / "expert")])
    out = main(["latents", str(run), "--worlds", "1", "--seconds", "0.1", "--out", str(tmp_path / "lat")])
    (row,) = out["results"]
    assert (row.mode, row.latent) == ("expert", "mu")
    assert "gap phi - mu" not in out["table"]
    args = load_run_args(run)
    env = make_env(dataclasses.replace(args.env, sim=dataclasses.replace(args.env.sim, num_envs=1)))
    with pytest.raises(ConfigError, match=r"^--latent: .*expert mode.*--latent mu"):
        load_policy(env, run_dir=run, train_args=args, latent="phi")
    _, description = load_policy(env, run_dir=run, train_args=args)
    assert "latent from mu" in description
