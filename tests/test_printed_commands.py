"""Every command the project prints for people to type runs as printed on a fresh clone.

The commands are taken from the shell blocks and the inline ``python -m legged_manip...`` spans of the README and of
each shipped policy's README (not from table rows, which record how a shipped file was made), and from the
end-of-run summary of ``train``. Each runs in a folder laid out as a fresh
clone (``resources/`` and ``sweeps/``, no ``logs/``), in order, in its cheapest form that still checks it:

- ``mkdir`` and ``cp`` run for real (a later command of the block reads what they made);
- ``python -m legged_manip.<tool> ...`` is parsed and checked by the tool itself, up to the point where it would
  build a simulator: ``train`` and ``play`` through their ``parse_args`` (flags, presets, run directories,
  checkpoints, ``--resume`` records), ``evaluate`` through its ``parse_args``, ``sweep`` with ``--dry-run``, the
  others by their argument parser; ``--help`` runs as it is;
- ``make <target>`` as ``make -n <target>`` (the target exists and its recipe expands).

Placeholders (``<run>``, ``<more>``) stand for a run directory (a copy of the shipped policy under ``logs/``) and a
number. No simulator is built: the whole file takes a few seconds.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from legged_manip import REPO_ROOT, train

DOCUMENTS = ("README.md", *sorted(str(p.relative_to(REPO_ROOT)) for p in (REPO_ROOT / "resources" / "policies").glob(
    "*/README.md")))
"""The files whose commands are checked (paths from the repository root)."""
RUN = "logs/widow_go1/run"
"""The run directory a placeholder stands for (a copy of the shipped policy)."""
PLACEHOLDERS = (("logs/widow_go1/<run>", RUN), ("logs/<task>/<run>", RUN), ("<run>", RUN), ("<more>", "2000"),
                ("<task>", "widow_go1"))
"""Placeholder -> what the check types instead."""
SHELL_BLOCK = re.compile(r"```(?:bash|sh|shell)\n(.*?)```", re.DOTALL)
INLINE = re.compile(r"`(python\s+-m\s+legged_manip\.[^`]*)`")


def shell_commands(text: str) -> list[str]:
    """The commands of the shell blocks of a Markdown ``text``, one string each: continuation lines joined,
    comments dropped, ``a && b`` split."""
    out = []
    for block in SHELL_BLOCK.findall(text):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            command: list[str] = []
            for word in [*words, "&&"]:
                if word == "&&":
                    if command:
                        out.append(shlex.join(command))
                    command = []
                else:
                    command.append(word)
    return out


def inline_commands(text: str) -> list[str]:
    """The ``python -m legged_manip...`` spans of running text (a span may wrap over lines), without those that
    show alternatives (``a|b``) and those in table rows: a policy's table records the command that made it, with the
    paths of the machine it ran on, for reading, not typing."""
    prose = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("|"))
    spans = (" ".join(m.split()) for m in INLINE.findall(prose))
    return [s for s in spans if "|" not in s]


def printed_commands() -> list[tuple[str, str]]:
    """``(document, command)`` for every command of :data:`DOCUMENTS`, in the order they appear (blocks first)."""
    found = []
    for doc in DOCUMENTS:
        text = (REPO_ROOT / doc).read_text()
        found += [(doc, c) for c in shell_commands(text)]
        found += [(doc, c) for c in inline_commands(text)]
    return found


def substitute(command: str) -> str:
    """``command`` with its placeholders replaced (:data:`PLACEHOLDERS`)."""
    for placeholder, value in PLACEHOLDERS:
        command = command.replace(placeholder, value)
    return command


class _Parsed(Exception):
    """Raised by the patched ``ArgumentParser.parse_args``: the command line parsed, nothing more is run."""


def _parse_only(monkeypatch: pytest.MonkeyPatch, module: str, argv: list[str]) -> None:
    """Run ``module``'s ``main`` until its argument parser has accepted ``argv``."""
    original = argparse.ArgumentParser.parse_args

    def parse(self: argparse.ArgumentParser, args: Any = None, namespace: Any = None) -> argparse.Namespace:
        original(self, args, namespace)
        raise _Parsed

    mod = importlib.import_module(module)
    main = getattr(mod, "main", None) or importlib.import_module(f"{module}.__main__").main
    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse)
    monkeypatch.setattr(sys, "argv", [module, *argv])
    try:
        main(argv) if inspect.signature(main).parameters else main()
    except _Parsed:
        return
    finally:
        monkeypatch.setattr(argparse.ArgumentParser, "parse_args", original)
    raise AssertionError(f"{module} ran past its argument parser")


class _Terminal:
    """A standard input that is a terminal (``play --mode teleop`` refuses anything else)."""

    def isatty(self) -> bool:
        return True


def check_python(monkeypatch: pytest.MonkeyPatch, module: str, argv: list[str], sandbox: Path) -> None:
    """The dry form of ``python -m module argv`` (the module docstring says which)."""
    try:
        if module == "legged_manip.train":
            parsed = train.parse_args(argv, devices=False)
            if isinstance(parsed, tuple):  # --resume: the run's record and a readable checkpoint
                from legged_manip.runs import latest_checkpoint, load_run_args, readable_checkpoint

                load_run_args(parsed[1])
                readable_checkpoint(latest_checkpoint(parsed[1]))
        elif module == "legged_manip.play":
            from legged_manip import play

            monkeypatch.setattr(sys, "stdin", _Terminal())
            play.parse_args(argv)
        elif module == "legged_manip.evaluate":
            from legged_manip.evaluate.__main__ import parse_args

            parse_args(argv)
        elif module == "legged_manip.sweep" and argv[:1] not in (["evaluate"], ["aggregate"]):
            from legged_manip import sweep

            sweep.main([*argv, "--dry-run", "--logs-dir", str(sandbox / "logs")])
        else:
            _parse_only(monkeypatch, module, argv)
    except SystemExit as err:
        if err.code not in (0, None):  # --help exits 0
            raise AssertionError(f"exit status {err.code!r}") from None


@pytest.fixture
def fresh_clone(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A folder laid out as a fresh clone (``resources/`` and ``sweeps/`` of this checkout, no ``logs/``), with the
    placeholder run: the shipped policy copied to :data:`RUN`; the working directory."""
    for name in ("resources", "sweeps"):
        (tmp_path / name).symlink_to(REPO_ROOT / name)
    shutil.copytree(REPO_ROOT / "resources" / "policies" / "widow_go1", tmp_path / RUN)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def run_command(command: str, sandbox: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The check of one printed ``command`` in ``sandbox``; AssertionError naming what failed."""
    words = shlex.split(substitute(command))
    if words[:2] == ["python", "-m"]:
        check_python(monkeypatch, words[2], words[3:], sandbox)
    elif words[0] == "make":
        done = subprocess.run(["make", "-n", *words[1:]], cwd=REPO_ROOT, capture_output=True, text=True,
                              timeout=60)
        assert done.returncode == 0, done.stderr
    elif words[0] in ("mkdir", "cp"):
        done = subprocess.run(words, cwd=sandbox, capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
    else:
        raise AssertionError(f"no check for a command of {words[0]!r}: add one to tests/test_printed_commands.py")


def test_the_documents_print_commands() -> None:
    """The extraction finds the commands (a change of the Markdown layout must not empty this test)."""
    commands = printed_commands()
    docs = {doc for doc, _ in commands}
    assert docs == set(DOCUMENTS), docs
    assert len(commands) >= 30
    assert ("README.md", "make train") in commands
    assert shell_commands("```bash\na --x 1 \\\n  --y 2  # note\nmkdir -p b && cp -r c b/d\n```\n") == [
        "a --x 1 --y 2", "mkdir -p b", "cp -r c b/d"]


def test_every_printed_command_runs_on_a_fresh_clone(fresh_clone: Path, monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """Each command of the READMEs, in order, in its dry form, in a fresh clone's layout."""
    failed = []
    for doc, command in printed_commands():
        try:
            run_command(command, fresh_clone, monkeypatch)
        except Exception as err:  # collect them all: one run names every broken command
            failed.append(f"{doc}: {command}\n    {type(err).__name__}: {str(err).strip()[:300]}")
        capsys.readouterr()
    assert not failed, "printed commands that fail:\n" + "\n".join(failed)


def test_the_end_of_run_hints_run(fresh_clone: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The play and resume commands of ``train``'s closing summary, placeholders filled, pass their checks."""
    lines = train.run_summary(Path(RUN), {}).splitlines()
    hints = [line.split(": ", 1)[1] for line in lines if line.startswith(("play:", "resume:"))]
    assert len(hints) == 2
    for hint in hints:
        run_command(hint, fresh_clone, monkeypatch)
