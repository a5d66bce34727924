"""Test set-up for the rsl_rl extensions."""

from __future__ import annotations

import sys
from pathlib import Path

# rsl_rl_ext is a top-level package of this repository; an editable install made before the package existed does not
# map it, so put the repository root on the path (a no-op once the install knows the package).
REPO_ROOT = Path(__file__).resolve().parents[2]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))
