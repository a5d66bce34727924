"""Errors that point at the command to type instead (no simulator is built)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from legged_manip import RESOURCES_DIR, play, runs


def test_a_folder_with_an_exported_policy_but_no_checkpoint_names_play_policy(tmp_path: Path) -> None:
    """``no checkpoint`` names the folder's ONNX file and the ``play --policy`` command that replays it."""
    folder = tmp_path / "onnx_only"
    shutil.copytree(RESOURCES_DIR / "policies" / "widow_go1" / "params", folder / "params")
    shutil.copytree(RESOURCES_DIR / "policies" / "widow_go1" / "exported", folder / "exported")
    onnx = folder / "exported" / "policy.onnx"
    assert runs.exported_policies(folder) == [onnx]
    with pytest.raises(FileNotFoundError) as err:
        runs.latest_checkpoint(folder)
    assert f"python -m legged_manip.play {folder} --policy {onnx}" in str(err.value)
    with pytest.raises(SystemExit) as exit_err:
        play.main([str(folder)])
    assert "no checkpoint" in str(exit_err.value.code) and f"--policy {onnx}" in str(exit_err.value.code)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(FileNotFoundError) as err:
        runs.latest_checkpoint(empty)
    assert str(err.value) == f"no checkpoint (model_<it>.pt) in {empty}"
