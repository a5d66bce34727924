"""How the command-line entry points end, one rule for all of them.

- 0: success;
- 2: a usage or config error, found before anything runs (the message names the flag, on stderr); tyro's and
  argparse's own parse errors use 2 as well;
- 1: a failure at run time: a Python traceback, a run whose check failed or whose MuJoCo C worker failed
  (:class:`RunFailed`);
- 128 + N: signal N (Ctrl-C 130, SIGTERM 143) stopped a training run after it saved a checkpoint; Ctrl-C in any
  other tool exits 130 with one line, not a traceback.

Each ``python -m legged_manip.<tool>`` ends through :func:`run_main`. Inside, a usage error is raised as
``SystemExit("error: ...")`` (so callers and tests can read the message), a failed run as :class:`RunFailed`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from confcheck import ConfigError

__all__ = ["INTERRUPTED", "RUN_FAILED", "USAGE_ERROR", "RunFailed", "check_device", "run_main"]

USAGE_ERROR = 2
"""Exit status of a usage or config error."""
RUN_FAILED = 1
"""Exit status of a run that failed at run time."""
INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT)."""


class RunFailed(SystemExit):
    """A run that started and failed a check (e.g. too few fresh actions): exit status 1, the message on stderr."""


def run_main(main: Callable[..., Any], *args: Any) -> None:
    """Call ``main(*args)`` as a program: a :class:`RunFailed` prints its message and exits 1, any other
    ``SystemExit`` carrying a message prints it and exits 2; integer exit statuses pass through; Ctrl-C that no tool
    handled prints one line instead of a traceback and exits 130."""
    try:
        main(*args)
    except RunFailed as err:
        print(err.code, file=sys.stderr, flush=True)
        raise SystemExit(RUN_FAILED) from None
    except SystemExit as err:
        if isinstance(err.code, str):
            print(err.code, file=sys.stderr, flush=True)
            raise SystemExit(USAGE_ERROR) from None
        raise
    except KeyboardInterrupt:  # a tool without its own Ctrl-C handling (training saves a checkpoint first)
        print("interrupted (Ctrl-C): stopped; what had not been written is lost", file=sys.stderr, flush=True)
        raise SystemExit(INTERRUPTED) from None


def check_device(device: str, flag: str = "--device") -> None:
    """Refuse a CUDA device this machine does not have, before anything is built or written."""
    if not device.startswith("cuda"):
        return
    import torch

    if not torch.cuda.is_available():
        raise ConfigError(f"{flag}: {device!r} but CUDA is not available here (torch {torch.__version__}, "
                          f"torch.cuda.is_available() is False); use {flag} cpu")
    index = int(device.split(":")[1]) if ":" in device else 0
    if index >= torch.cuda.device_count():
        raise ConfigError(f"{flag}: {device!r} but this machine has {torch.cuda.device_count()} CUDA device(s): "
                          f"use cuda:0 to cuda:{torch.cuda.device_count() - 1}")
