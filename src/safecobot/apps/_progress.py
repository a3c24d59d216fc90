"""What every long command shows while it works, and where its outputs are when it is done.

One look for all scenarios, the demo and the servers:

- :func:`phase`: a spinner with a line of text for a set-up step of unknown length (building the
  cell, learning the background); on a console that is not a terminal (a pipe, a log) the line is
  printed once instead;
- :func:`warm_up`: the phase that compiles (or loads from Numba's cache) the kernels a run uses,
  saying truthfully whether the cache is cold (the first run compiles for a minute or two);
- :func:`bar`: a progress bar over simulated seconds, legs, runs ..., with elapsed and remaining
  time;
- :func:`report_outputs`: the absolute paths of the files a command wrote.

rich is imported here, so modules that only need the command line's help do not pay for it.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn


def numba_cache_is_warm() -> bool:
    """Whether Numba has cached safecobot's kinematics kernels, which every run uses (``*.nbi`` index
    files in ``kinematics/__pycache__``, or anywhere under ``NUMBA_CACHE_DIR`` when that is set).
    False on a fresh checkout: the first run compiles."""
    cache_dir = os.environ.get("NUMBA_CACHE_DIR")
    if cache_dir:
        return next(Path(cache_dir).rglob("*_kernels*.nbi"), None) is not None
    folder = Path(__file__).resolve().parents[1] / "kinematics" / "__pycache__"
    return folder.is_dir() and next(folder.glob("_kernels*.nbi"), None) is not None


def warm_up_text(short: bool = False) -> str:
    """The warm-up phase's line: a cold cache compiles the kernels (about 1-2 minutes), a warm one loads
    them; ``short`` for a progress bar's description."""
    if numba_cache_is_warm():
        return "warming up" if short else "warming up (loads the cached Numba kernels, compiles any not cached yet)"
    if short:
        return "compiling Numba kernels, first run: 1-2 min"
    return "compiling Numba kernels (first run: about 1-2 min, cached afterwards)"


@contextmanager
def phase(console: Console, text: str, compiles: bool = False) -> Iterator[None]:
    """Show ``text`` with a spinner while the block runs (printed once where the console is no terminal).

    ``compiles``: the step runs kernels for the first time; on a cold Numba cache the text says that
    it compiles them.
    """
    if compiles and not numba_cache_is_warm():
        text = f"{text} ({warm_up_text(short=True)})"
    if not console.is_terminal:
        console.print(f"{text} ...", highlight=False, soft_wrap=True)
        yield
        return
    with console.status(f"{text} ...", spinner="dots"):
        yield


def warm_up(console: Console) -> AbstractContextManager[None]:
    """:func:`phase` for compiling / loading the kernels of a run (:func:`warm_up_text`)."""
    return phase(console, warm_up_text())


class Bar:
    """A task of a :func:`bar`: ``update(completed)``, ``advance(amount)`` and ``describe(text)``."""

    def __init__(self, progress: Progress, description: str, total: float) -> None:
        self._progress = progress
        self._task = progress.add_task(description, total=total)

    def update(self, completed: float) -> None:
        self._progress.update(self._task, completed=completed)

    def advance(self, amount: float = 1.0) -> None:
        self._progress.advance(self._task, amount)

    def describe(self, text: str) -> None:
        self._progress.update(self._task, description=text)


@contextmanager
def bar(console: Console, description: str, total: float, unit: str = "s simulated") -> Iterator[Bar]:
    """A progress bar of ``total`` ``unit`` (e.g. simulated seconds) with elapsed and remaining time.

    The bar disappears when the block ends (the command then prints its summary). On a console that
    is not a terminal, the description is printed once instead of a bar.
    """
    columns = (
        SpinnerColumn(),
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.4g}/{task.total:.4g} " + unit),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
    )
    if not console.is_terminal:
        console.print(f"{description} ({total:g} {unit}) ...", highlight=False, soft_wrap=True)
    with Progress(*columns, console=console, transient=True, disable=not console.is_terminal) as progress:
        yield Bar(progress, description, total)


def written_since(folder: Path, since: float) -> list[Path]:
    """The files directly in ``folder`` modified at or after ``since`` (a ``time.time()``), by name."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.is_file() and p.stat().st_mtime >= since - 0.05)


def report_outputs(console: Console, files: list[Path], what: str = "outputs") -> None:
    """Print the absolute path of every file in ``files`` (one per line), or that there is none."""
    if not files:
        console.print(f"{what}: none written", highlight=False)
        return
    console.print(f"{what}:", highlight=False)
    for p in files:
        console.print(f"  {Path(p).resolve()}", highlight=False, soft_wrap=True)


__all__ = ["phase", "warm_up", "warm_up_text", "numba_cache_is_warm", "bar", "Bar", "written_since", "report_outputs"]
