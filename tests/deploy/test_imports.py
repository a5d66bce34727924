"""The deploy runtime imports neither the simulator nor the training code, and its ONNX path needs no torch."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
FORBIDDEN = ("warp", "newton", "mujoco", "mujoco_warp", "rsl_rl", "rsl_rl_ext", "tensordict", "gymnasium",
             "legged_manip.sim", "legged_manip.envs", "legged_manip.train", "legged_manip.tasks",
             "legged_manip.play", "legged_manip.export")
"""Top-level packages and modules the runtime must not load."""

PROBE = """
import importlib, json, pkgutil, sys
import legged_manip.deploy
for info in pkgutil.iter_modules(legged_manip.deploy.__path__):  # every module of the package
    importlib.import_module("legged_manip.deploy." + info.name)
from legged_manip.deploy.runtime import PolicyRuntime
runtime = PolicyRuntime.from_file(sys.argv[1])
forbidden = tuple(json.loads(sys.argv[2]))
loaded = sorted(m for m in sys.modules if m in forbidden or m.startswith(tuple(f + "." for f in forbidden)))
print(json.dumps({"forbidden": loaded, "torch": "torch" in sys.modules, "ort": "onnxruntime" in sys.modules}))
"""


def test_runtime_imports_no_simulator_no_training_code_and_no_torch_for_onnx() -> None:
    """Importing the deploy package and running an ONNX policy loads none of the forbidden modules, nor torch."""
    onnx = REPO / "resources" / "policies" / "widow_go1" / "exported" / "policy.onnx"
    out = subprocess.run([sys.executable, "-c", PROBE, str(onnx), json.dumps(FORBIDDEN)], cwd=REPO,
                         capture_output=True, text=True, timeout=120, check=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result == {"forbidden": [], "torch": False, "ort": True}


def test_setup_declares_the_deploy_extra_and_the_requirement_list_matches() -> None:
    """``pip install legged-manip[deploy]`` and ``requirements.txt`` name the same runtime dependencies."""
    setup = (REPO / "setup.py").read_text()
    assert '"deploy": ["numpy", "onnxruntime"]' in setup
    lines = (REPO / "legged_manip" / "deploy" / "requirements.txt").read_text().splitlines()
    assert [line for line in lines if line and not line.startswith("#")] == ["numpy", "onnxruntime"]
