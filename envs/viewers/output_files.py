"""Output files written under a temporary name and renamed when complete.

Every file a tailsitter tool writes (a recording, a video, a table, a plot, an agent) is first
written as ``<stem>.incomplete-<pid><suffix>`` next to its final name and renamed
(:func:`os.replace`, atomic on one file system) only once it is complete. So a run killed at any
instant, even by SIGKILL, never leaves a file under its final name that reads as complete: what it
leaves is named ``incomplete``. A run that is interrupted (SIGINT, SIGTERM) finalises what it has
(the video's container, the recording's footer) and names it ``<stem>.partial<suffix>``
(:func:`partial_path`), so a rerun without ``--overwrite`` is not refused by a file that only
holds the first seconds of a flight.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path

INCOMPLETE = "incomplete"
PARTIAL = "partial"


def temporary_path(path: str | Path) -> Path:
    """Where ``path`` is written until it is complete: ``<stem>.incomplete-<pid><suffix>`` beside it
    (the suffix kept, so writers that choose a format by extension, e.g. ffmpeg, still do)."""
    path = Path(path)
    return path.with_name(f"{path.stem}.{INCOMPLETE}-{os.getpid()}{path.suffix}")


def partial_path(path: str | Path) -> Path:
    """The name of a finalised output of an interrupted run: ``out/flight.partial.mp4``."""
    path = Path(path)
    return path.with_name(f"{path.stem}.{PARTIAL}{path.suffix}")


class OutputFile:
    """One output file: written at :attr:`temporary`, then :meth:`commit` (complete: renamed to
    :attr:`path`), :meth:`keep_partial` (finalised after an interrupt: renamed to
    :func:`partial_path`) or :meth:`discard` (removed). The parent folder is created."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.temporary = temporary_path(self.path)
        self.final: Path | None = None  # where the file ended up
        self.path.parent.mkdir(parents=True, exist_ok=True)

    def commit(self) -> Path | None:
        """Rename the complete file to its final name (None if nothing was written)."""
        return self._move(self.path)

    def keep_partial(self) -> Path | None:
        """Rename the finalised file of an interrupted run to its partial name (None if nothing was written)."""
        return self._move(partial_path(self.path))

    def discard(self) -> None:
        """Delete the temporary file (nothing is kept)."""
        self.temporary.unlink(missing_ok=True)

    def _move(self, target: Path) -> Path | None:
        if not self.temporary.exists():
            return None
        os.replace(self.temporary, target)
        self.final = target
        return target


def write_atomically(path: str | Path, write: Callable[[Path], None]) -> Path:
    """``write(temporary_path)`` then rename it to ``path``; on any exception (an interrupt too)
    the temporary file is removed and ``path`` is left as it was."""
    output = OutputFile(path)
    try:
        write(output.temporary)
    except BaseException:
        output.discard()
        raise
    output.commit()
    return output.path


def write_text_atomically(path: str | Path, text: str) -> Path:
    """``path`` with the content ``text``, written under a temporary name and renamed."""
    return write_atomically(path, lambda tmp: tmp.write_text(text))


def replace_directory(directory: str | Path, fill: Callable[[Path], None]) -> Path:
    """Write a folder of files (e.g. an agent) as one output: ``fill(temporary_folder)``, then the
    temporary folder takes the place of ``directory`` (an existing one is moved aside and removed
    after the swap). On any exception the temporary folder is removed and ``directory`` is left
    as it was."""
    directory = Path(directory)
    directory.parent.mkdir(parents=True, exist_ok=True)
    staging = directory.with_name(f"{directory.name}.{INCOMPLETE}-{os.getpid()}")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    try:
        fill(staging)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    old = directory.with_name(f"{directory.name}.replaced-{os.getpid()}")
    shutil.rmtree(old, ignore_errors=True)
    if directory.exists():
        os.replace(directory, old)
    os.replace(staging, directory)
    shutil.rmtree(old, ignore_errors=True)
    return directory
