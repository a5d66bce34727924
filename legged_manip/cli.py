"""How the command-line entry points end, one rule for all of them.

- 0: success;
- 2: a usage or config error, found before anything runs (the message names the flag, on stderr); tyro's and
  argparse's own parse errors use 2 as well;
- 1: a failure at run time: a Python traceback, or a run whose check failed (:class:`RunFailed`);
- 128 + N: signal N (Ctrl-C 130, SIGTERM 143) stopped a training run after it saved a checkpoint.

Each ``python -m legged_manip.<tool>`` ends through :func:`run_main`. Inside, a usage error is raised as
``SystemExit("error: ...")`` (so callers and tests can read the message), a failed run as :class:`RunFailed`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from confcheck import ConfigError

__all__ = ["RUN_FAILED", "USAGE_ERROR", "RunFailed", "check_device", "run_main"]

USAGE_ERROR = 2
"""Exit status of a usage or config error."""
RUN_FAILED = 1
"""Exit status of a run that failed at run time."""


class RunFailed(SystemExit):
    """A run that started and failed a check (e.g. too few fresh actions): exit status 1, the message on stderr."""


def run_main(main: Callable[..., Any], *args: Any) -> None:
    """Call ``main(*args)`` as a program: a :class:`RunFailed` prints its message and exits 1, any other
    ``SystemExit`` carrying a message prints it and exits 2; integer exit statuses pass through."""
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
