"""What every ``tailsitter-*`` command line shares: help formatting, checked argument types,
output checks made before anything flies, the exit status of an interrupted run, and the unit
labels of printed and written quantities.

Exit statuses: 0 success, 1 a run that failed, 2 a usage error (argparse's ``error:`` line), 130
interrupted (Ctrl-C), as shells report SIGINT.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

EXIT_INTERRUPTED = 130


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every option's help ends with its default (unless the help already says what the default
    is); descriptions and epilogs keep their line breaks, without reStructuredText's double backquotes."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text.lower():
            return text
        return super()._get_help_string(action)

    def _format_text(self, text):
        return super()._format_text(text.replace("``", ""))


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int(text, 1)


def non_negative_int(text: str) -> int:
    """argparse type: an integer >= 0 (seeds)."""
    return _int(text, 0)


def _int(text: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {value}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    return _float(text, allow_zero=False)


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    return _float(text, allow_zero=True)


def _float(text: str, allow_zero: bool) -> float:
    expected = f"expected a finite number {'>=' if allow_zero else '>'} 0, got {text!r}"
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(expected) from None
    if not (math.isfinite(value) and (value >= 0 if allow_zero else value > 0)):
        raise argparse.ArgumentTypeError(expected)
    return value


def env_id(text: str) -> str:
    """argparse type: a tailsitter id or alias (:data:`tailsitter.envs.ENV_ALIASES`) -> the full id."""
    from tailsitter.envs import resolve_env_id

    try:
        return resolve_env_id(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _probe_directory(directory: Path) -> str | None:
    """Create ``directory`` (and its parents) and write a probe file in it; an error message or None."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=directory, prefix=".write-test-"):
            pass
    except OSError as error:
        return f"cannot write to {directory}: {error.strerror or error}"
    return None


def output_file_problem(path: str | Path, overwrite: bool, option: str) -> str | None:
    """Why ``path`` cannot be written as an output file (or None): its folder must be writable
    (created if missing) and an existing file is replaced only with ``--overwrite``."""
    path = Path(path)
    if path.is_dir():
        return f"{option} {path} is a folder, expected a file name"
    if path.exists() and not overwrite:
        return f"{option} {path} exists; pass --overwrite to replace it"
    problem = _probe_directory(path.parent if str(path.parent) else Path("."))
    if problem is None and path.exists() and not os.access(path, os.W_OK):
        problem = f"cannot write to {path}: permission denied"
    return f"{option} {path}: {problem}" if problem else None


def output_dir_problem(path: str | Path, overwrite: bool, option: str) -> str | None:
    """Why ``path`` cannot be an output folder (or None): a non-empty folder is reused only with
    ``--overwrite``; the folder is created and must be writable."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        return f"{option} {path} exists and is not a folder"
    if path.is_dir() and any(path.iterdir()) and not overwrite:
        return f"{option} {path} exists and is not empty; pass --overwrite to replace its results"
    problem = _probe_directory(path)
    return f"{option} {path}: {problem}" if problem else None


def parse_args_with_out_dir(parser: argparse.ArgumentParser, argv: list[str] | None,
                            overwrite: bool = True) -> argparse.Namespace:
    """``parser.parse_args(argv)`` with its ``--out`` folder checked (:func:`output_dir_problem`:
    argparse's ``error:`` line, exit status 2) and made, before any work."""
    args = parser.parse_args(argv)
    problem = output_dir_problem(args.out, overwrite, "--out")
    if problem:
        parser.error(problem)
    Path(args.out).mkdir(parents=True, exist_ok=True)
    return args


def _unit_table(labels) -> dict[str, str]:
    """The unit of each kind of quantity a summary prints, from :mod:`tailsitter.envs.units`."""
    table = {"length": labels.length, "speed": labels.speed, "time": labels.time, "force": labels.force,
             "torque": labels.torque, "angle": labels.angle, "acceleration": labels.acceleration}
    if labels.normalised:
        table.update(impulse=labels.force, torque_impulse=labels.torque)
    else:
        table.update(impulse=f"{labels.force}·{labels.time}", torque_impulse=f"{labels.torque}·{labels.time}")
    return table


def _unit_labels_by_system() -> dict[str, dict[str, str]]:
    from tailsitter.envs.units import NORMALISED, SI

    return {"SI": _unit_table(SI), "normalised": _unit_table(NORMALISED)}


UNIT_LABELS = _unit_labels_by_system()
"""Unit of each kind of quantity in each unit system (what goes inside ``[...]``): the viewers'
labels (:mod:`tailsitter.envs.units`), so summaries, tables, plots and videos agree."""


def unit_system(airframe) -> str:
    """``"normalised"`` for Hauser's normalised PVTOL (the ``pvtol`` preset, g = 1: its lengths,
    speeds, forces and times are not metres, m/s, newtons and seconds), else ``"SI"``; the rule
    of :func:`tailsitter.envs.units.unit_labels`."""
    from tailsitter.envs.units import unit_labels

    return "normalised" if unit_labels(airframe).normalised else "SI"


def report_interrupted(what: str) -> int:
    """Print what an interrupted run kept (to stderr) and return the exit status 130."""
    print(f"\ninterrupted: {what}", file=sys.stderr)
    return EXIT_INTERRUPTED
