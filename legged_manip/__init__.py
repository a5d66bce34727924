"""legged-manip: a unified whole-body policy for a legged manipulator (Go1 + WidowX 250s).

Reproduces "Deep Whole-Body Control: Learning a Unified Policy for Manipulation and Locomotion"
(Fu, Cheng, Pathak, CoRL 2022) on Newton (MuJoCo-Warp) and rsl-rl-lib.
"""

from pathlib import Path

__version__ = "0.1.0"

PACKAGE_ROOT = Path(__file__).resolve().parent
REPO_ROOT = PACKAGE_ROOT.parent
RESOURCES_DIR = REPO_ROOT / "resources"
LOGS_DIR = REPO_ROOT / "logs"
