"""Keyboard teleoperation: EE goal (l, p, y) and base velocity commands from key presses, the gripper on a key.

The key handling is pure (:func:`split_keys`, :func:`apply_key`) and works on any key sequence; reading the
terminal (raw mode, non-blocking stdin) is :class:`TerminalKeys`, kept apart so tests never touch a terminal.

Keys (one press = one step of the setting; held keys repeat at the terminal's rate):

====================  ==========================================
``w`` / ``s``         EE goal radius l out / in
``r`` / ``f``         EE goal pitch p up / down
``a`` / ``d``         EE goal yaw y left / right
arrow up / down       forward velocity v_x faster / slower
arrow left / right    yaw rate left / right
space                 stop the base (velocity command 0)
``g``                 close / open the gripper
``h``                 EE goal back home
``q`` or Esc          quit
====================  ==========================================
"""

from __future__ import annotations

import atexit
import dataclasses
import math
import os
import select
import sys
from dataclasses import dataclass
from typing import Annotated, Any, TextIO

from confcheck import Pair, Range
from legged_manip.evaluate.checks import check_config

ARROWS: dict[str, str] = {"\x1b[A": "up", "\x1b[B": "down", "\x1b[C": "right", "\x1b[D": "left",
                          "\x1bOA": "up", "\x1bOB": "down", "\x1bOC": "right", "\x1bOD": "left"}
"""Terminal escape sequences of the arrow keys (normal and application cursor mode)."""
ESC = "esc"
"""Name of a lone Escape key."""

EE_KEYS: dict[str, tuple[int, int]] = {"w": (0, +1), "s": (0, -1), "r": (1, +1), "f": (1, -1),
                                       "a": (2, +1), "d": (2, -1)}
"""Key -> (column of (l, p, y), direction)."""
VELOCITY_KEYS: dict[str, tuple[int, int]] = {"up": (0, +1), "down": (0, -1), "left": (1, +1), "right": (1, -1)}
"""Key -> (column of (v_x, yaw rate), direction)."""
HELP = ("teleop: w/s l out/in, r/f pitch up/down, a/d yaw left/right, arrows v_x and yaw rate, space stop, "
        "g gripper, h home, q quit")
"""One line of help printed when teleop starts."""


TELEOP_PATH = "teleop"
"""Name of a :class:`TeleopCfg` in messages (``teleop.l_step``)."""
_STEP = Range(0.0, 10.0, low_open=True)
"""Bounds of a step per key press: > 0."""
_BOUNDS = Pair(-10.0, 10.0)
"""Bounds of a (min, max) command range."""


@dataclass(kw_only=True, frozen=True)
class TeleopCfg:
    """Step sizes and bounds of the teleop commands (the bounds default to the task's command ranges)."""

    l_step: Annotated[float, _STEP] = 0.02
    """EE goal radius change per key press [m]."""
    p_step: Annotated[float, _STEP] = 0.05
    """EE goal pitch change per key press [rad]."""
    y_step: Annotated[float, _STEP] = 0.05
    """EE goal yaw change per key press [rad]."""
    vx_step: Annotated[float, _STEP] = 0.1
    """Forward velocity change per key press [m/s]."""
    yaw_rate_step: Annotated[float, _STEP] = 0.2
    """Yaw-rate change per key press [rad/s]."""
    l_range: Annotated[tuple[float, float], _BOUNDS] = (0.2, 0.7)
    """EE goal radius bounds [m] (the task's training range)."""
    p_range: Annotated[tuple[float, float], _BOUNDS] = (-2.0 * math.pi / 5.0, math.pi / 5.0)
    """EE goal pitch bounds [rad]."""
    y_range: Annotated[tuple[float, float], _BOUNDS] = (-3.0 * math.pi / 5.0, 3.0 * math.pi / 5.0)
    """EE goal yaw bounds [rad]."""
    vx_range: Annotated[tuple[float, float], _BOUNDS] = (0.0, 0.9)
    """Forward velocity bounds [m/s] (the task's: forward only)."""
    yaw_rate_range: Annotated[tuple[float, float], _BOUNDS] = (-1.0, 1.0)
    """Yaw-rate bounds [rad/s]."""
    home: Annotated[tuple[float, float, float], Range(-10.0, 10.0)] = (0.5, 0.35, 0.0)
    """EE goal at the start and after ``h``, (l, p, y)."""

    def __post_init__(self) -> None:
        """Check the declared bounds (names ``teleop.*``)."""
        check_config(self, TELEOP_PATH)

    @property
    def sphere_ranges(self) -> tuple[tuple[float, float], ...]:
        """Bounds of (l, p, y)."""
        return (self.l_range, self.p_range, self.y_range)

    @property
    def sphere_steps(self) -> tuple[float, float, float]:
        """Steps of (l, p, y)."""
        return (self.l_step, self.p_step, self.y_step)


@dataclass(frozen=True)
class TeleopState:
    """What the operator commands."""

    sphere: tuple[float, float, float]
    """EE goal (l [m], p [rad], y [rad]) in the task's goal frame."""
    velocity: tuple[float, float] = (0.0, 0.0)
    """(v_x [m/s], yaw rate [rad/s])."""
    gripper_closed: bool = False
    """Fingers commanded closed."""
    quit: bool = False
    """The operator asked to stop."""


def initial_state(cfg: TeleopCfg) -> TeleopState:
    """The state teleop starts in: EE goal home, base still, gripper open."""
    return TeleopState(sphere=cfg.home)


def split_keys(data: str) -> list[str]:
    """Key names of raw terminal input: arrow escape sequences become ``up``/``down``/``left``/``right``, a lone
    Escape ``esc``, every other character itself (lower-cased letters)."""
    keys: list[str] = []
    i = 0
    while i < len(data):
        seq = data[i:i + 3]
        if seq in ARROWS:
            keys.append(ARROWS[seq])
            i += 3
        elif data[i] == "\x1b":
            keys.append(ESC)
            i += 1
        else:
            keys.append(data[i].lower())
            i += 1
    return keys


def _clip(value: float, bounds: tuple[float, float]) -> float:
    return min(max(value, bounds[0]), bounds[1])


def apply_key(state: TeleopState, key: str, cfg: TeleopCfg) -> TeleopState:
    """The state after one key press (unknown keys change nothing)."""
    if key in EE_KEYS:
        column, sign = EE_KEYS[key]
        sphere = list(state.sphere)
        sphere[column] = _clip(sphere[column] + sign * cfg.sphere_steps[column], cfg.sphere_ranges[column])
        return dataclasses.replace(state, sphere=(sphere[0], sphere[1], sphere[2]))
    if key in VELOCITY_KEYS:
        column, sign = VELOCITY_KEYS[key]
        velocity = list(state.velocity)
        step, bounds = (cfg.vx_step, cfg.vx_range) if column == 0 else (cfg.yaw_rate_step, cfg.yaw_rate_range)
        # Round to the step grid so repeated presses return exactly to zero
        velocity[column] = _clip(round((velocity[column] + sign * step) / step) * step, bounds)
        return dataclasses.replace(state, velocity=(velocity[0], velocity[1]))
    if key == " ":
        return dataclasses.replace(state, velocity=(0.0, 0.0))
    if key == "g":
        return dataclasses.replace(state, gripper_closed=not state.gripper_closed)
    if key == "h":
        return dataclasses.replace(state, sphere=cfg.home)
    if key in ("q", ESC):
        return dataclasses.replace(state, quit=True)
    return state


def apply_keys(state: TeleopState, data: str, cfg: TeleopCfg) -> TeleopState:
    """The state after the key presses in raw terminal input ``data``."""
    for key in split_keys(data):
        state = apply_key(state, key, cfg)
    return state


def status_line(state: TeleopState, ee_error: float | None = None) -> str:
    """One line describing the commands (and the EE error [m] when given)."""
    l, p, y = state.sphere  # noqa: E741
    vx, wz = state.velocity
    err = "" if ee_error is None else f" | EE error {100.0 * ee_error:5.1f} cm"
    return (f"goal l {l:.2f} m p {p:+.2f} y {y:+.2f} | v_x {vx:.1f} m/s yaw {wz:+.1f} rad/s | "
            f"gripper {'closed' if state.gripper_closed else 'open  '}{err}")


class TerminalKeys:
    """Non-blocking key reading from a terminal in cbreak mode (restored on exit); a no-op source elsewhere."""

    def __init__(self, stream: TextIO | None = None) -> None:
        """Read from ``stream`` (standard input by default)."""
        self.stream = sys.stdin if stream is None else stream
        self._saved: Any = None

    def __enter__(self) -> TerminalKeys:
        """Switch the terminal to cbreak mode (keys arrive without Enter, no echo)."""
        if self.stream.isatty():
            import termios
            import tty

            fd = self.stream.fileno()
            self._saved = termios.tcgetattr(fd)
            tty.setcbreak(fd)
            atexit.register(self.__exit__, None, None, None)  # restored even when the replay dies
        return self

    def __exit__(self, *exc: object) -> None:
        """Restore the terminal."""
        if self._saved is not None:
            import termios

            termios.tcsetattr(self.stream.fileno(), termios.TCSADRAIN, self._saved)
            self._saved = None

    def read(self) -> str:
        """Everything typed since the last call ("" when nothing was, or when the input is not a terminal)."""
        if self._saved is None:
            return ""
        fd = self.stream.fileno()
        chunks = []
        while select.select([fd], [], [], 0.0)[0]:
            data = os.read(fd, 64)
            if not data:
                break
            chunks.append(data.decode(errors="ignore"))
        return "".join(chunks)
