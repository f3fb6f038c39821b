"""What every ``tailsitter-*`` command line shares: help formatting, checked argument types,
output checks made before anything flies, the exit status of an interrupted run, and the unit
labels of printed and written quantities.

Exit statuses: 0 success, 1 a run that failed, 2 a usage error (argparse's ``error:`` line), 130
interrupted (Ctrl-C, SIGINT) and 143 terminated (SIGTERM: what ``timeout``, a batch scheduler or a
container stop sends), as shells report those signals. Inside :func:`stop_signals` SIGTERM raises
:class:`Terminated`, a ``KeyboardInterrupt``, so every tool keeps and finalises what it did on
either signal the same way; a second signal while it does so is ignored (SIGKILL still stops it).

Output checks (:func:`output_file_problem`, :func:`output_dir_problem`) create nothing: a rejected
argument leaves no folder behind; the outputs are made when they are written.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

EXIT_INTERRUPTED = 130
"""128 + SIGINT."""
EXIT_TERMINATED = 143
"""128 + SIGTERM."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised (inside :func:`stop_signals`) where SIGINT raises ``KeyboardInterrupt``."""


class StopSignals:
    """SIGINT raises ``KeyboardInterrupt`` and SIGTERM :class:`Terminated`, once: a later signal
    is only counted (the outputs are being finalised). :attr:`received` is the first signal."""

    def __init__(self):
        self.received: int | None = None
        self.ignored = 0
        self._previous: dict[int, object] = {}
        self._holding = 0
        self._pending: KeyboardInterrupt | None = None

    def _handle(self, signum, frame) -> None:
        if self.received is not None:
            self.ignored += 1
            return
        self.received = signum
        error = Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()
        if self._holding:
            self._pending = error
            return
        raise error

    @contextlib.contextmanager
    def held(self) -> Iterator[None]:
        """Within: a stop signal waits until the block is done, then raises as it would have (so
        that what the block writes is written whole: an episode's row and its record together)."""
        self._holding += 1
        try:
            yield
        finally:
            self._holding -= 1
        if not self._holding and self._pending is not None:
            error, self._pending = self._pending, None
            raise error

    def install(self) -> None:
        """(Re)install the handlers (after a library, e.g. Ray, replaced them); main thread only."""
        if threading.current_thread() is not threading.main_thread():
            return
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous = signal.signal(signum, self._handle)
            self._previous.setdefault(signum, previous)

    def restore(self) -> None:
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)
        self._previous.clear()


@contextlib.contextmanager
def stop_signals() -> Iterator[StopSignals]:
    """Within: SIGTERM handled like SIGINT (see :class:`StopSignals`); the handlers before are restored after."""
    handlers = StopSignals()
    handlers.install()
    try:
        yield handlers
    finally:
        handlers.restore()


def terminated(error: BaseException | None = None, stop: StopSignals | None = None) -> bool:
    """Whether the stop was SIGTERM: ``error`` a :class:`Terminated`, or ``stop`` received SIGTERM
    first (a library, e.g. Ray, may re-raise the interrupt as a plain ``KeyboardInterrupt``)."""
    return isinstance(error, Terminated) or (stop is not None and stop.received == signal.SIGTERM)


def interrupt_status(error: BaseException | None = None, stop: StopSignals | None = None) -> int:
    """143 after SIGTERM (:func:`terminated`), else 130 (SIGINT)."""
    return EXIT_TERMINATED if terminated(error, stop) else EXIT_INTERRUPTED


def announce_run_time(prog: str, measured: str) -> None:
    """Print (to stderr) how long a benchmark script takes: ``measured`` says what was measured,
    on which machine and when; a loaded machine takes longer (the load average now is added)."""
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{prog}: {measured}; load average now {load:.1f} on {os.cpu_count()} CPUs (a loaded machine takes longer)",
          file=sys.stderr, flush=True)


def add_version(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """``--version``: print ``<prog> <tailsitter's version>`` and exit 0."""
    from tailsitter import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    return parser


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
    """Whether ``directory`` can be made and written, without making it: its nearest existing
    ancestor must be a folder in which a probe file can be written (and is removed again); an
    error message or None."""
    existing = Path(os.path.abspath(directory))
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        return f"cannot write to {directory}: {existing} is not a folder"
    try:
        with tempfile.NamedTemporaryFile(dir=existing, prefix=".write-test-"):
            pass
    except OSError as error:
        return f"cannot write to {directory}: {error.strerror or error}"
    return None


def output_file_problem(path: str | Path, overwrite: bool, option: str) -> str | None:
    """Why ``path`` cannot be written as an output file (or None): its folder must be writable
    (it is not created here) and an existing file is replaced only with ``--overwrite``."""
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
    ``--overwrite``; the folder must be creatable and writable (it is not created here)."""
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


def report_interrupted(what: str, error: BaseException | None = None, stop: StopSignals | None = None) -> int:
    """Print what an interrupted run kept (to stderr) and return its exit status: 143 after
    SIGTERM (:func:`terminated`), else 130."""
    name = "terminated (SIGTERM)" if terminated(error, stop) else "interrupted"
    print(f"\n{name}: {what}", file=sys.stderr)
    return interrupt_status(error, stop)
