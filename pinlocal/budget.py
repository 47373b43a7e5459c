"""Cooperative time limit (``--max-seconds``) and a terminal status line for long runs.

Long loops (the engine's degree loop, the order schedule of ``analyze``, the
minors loop through :func:`pinlocal.progress.progress`) call
:func:`checkpoint`; inside a :func:`time_limit` block it

* raises :class:`TimeLimitExceeded` once the deadline has passed — between two
  steps, so no data structure is left half-updated (no signal, no thread);
* redraws one status line on stderr, only when stderr is a terminal and the
  run has already taken :data:`SHOW_AFTER` seconds (JSON on stdout, pipes,
  logs and CI output are never touched; ``PINLOCAL_PROGRESS=0`` silences it).

Outside a :func:`time_limit` block :func:`checkpoint` does nothing (one
context-variable lookup), so library calls are unaffected.  The limit lives in
a :class:`contextvars.ContextVar` rather than in every signature because it is
a property of the *run* (like a cancel scope), not of the mathematics: it
never changes a result, it only stops the computation.

Examples
--------
>>> with time_limit(60, "demo"):
...     checkpoint("degree", "1/4")      # well within the limit: nothing happens
>>> checkpoint("degree", "1/4")          # no limit active: nothing happens
"""
from __future__ import annotations

import contextlib
import contextvars
import os
import shutil
import sys
import time
from dataclasses import dataclass, field
from typing import Iterator, TextIO

from .errors import PinlocalError

__all__ = ["TimeLimitExceeded", "time_limit", "checkpoint", "SHOW_AFTER"]

SHOW_AFTER = 1.0          # seconds before the status line appears (short runs stay silent)
_REDRAW = 0.2             # seconds between redraws


class TimeLimitExceeded(PinlocalError):
    """The ``--max-seconds`` budget ran out (the message says where the work was)."""


@dataclass
class _Run:
    seconds: float | None
    label: str
    stream: TextIO
    show: bool
    start: float = field(default_factory=time.monotonic)
    stages: dict = field(default_factory=dict)
    last_draw: float = 0.0
    drawn: bool = False

    def where(self) -> str:
        return ", ".join(f"{k} {v}" for k, v in self.stages.items())


_RUN: contextvars.ContextVar[_Run | None] = contextvars.ContextVar("pinlocal_run", default=None)


def _is_terminal(stream: TextIO) -> bool:
    if os.environ.get("PINLOCAL_PROGRESS", "1") == "0":
        return False
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


@contextlib.contextmanager
def time_limit(seconds: float | None, label: str = "", stream: TextIO | None = None) -> Iterator[None]:
    """Run the block under a cooperative deadline of ``seconds`` (``None``: no limit) with a status line.

    Parameters
    ----------
    seconds : float or None
        Wall-clock budget; :func:`checkpoint` raises :class:`TimeLimitExceeded` after it.
    label : str
        What runs (``"analyze models/x.toml"``), first word of the status line and of the message.
    stream : text stream, optional
        Where the status line goes (default ``sys.stderr``; drawn only on a terminal).
    """
    stream = sys.stderr if stream is None else stream
    run = _Run(seconds, label, stream, _is_terminal(stream))
    token = _RUN.set(run)
    try:
        yield
    finally:
        _RUN.reset(token)
        if run.drawn:
            stream.write("\r\033[K")
            stream.flush()


def checkpoint(stage: str, value: object = "") -> None:
    """Record that the run reached ``stage value`` (e.g. ``"order", 8``); stop if over the time limit.

    Raises
    ------
    TimeLimitExceeded
        With one line: the label, the limit, the stages reached.
    """
    run = _RUN.get()
    if run is None:
        return
    run.stages[stage] = value
    now = time.monotonic()
    elapsed = now - run.start
    if run.seconds is not None and elapsed > run.seconds:
        raise TimeLimitExceeded(f"{run.label}: --max-seconds {run.seconds:g} exceeded after {elapsed:.1f} s "
                                f"(reached {run.where()})")
    if run.show and elapsed >= SHOW_AFTER and now - run.last_draw >= _REDRAW:
        limit = f" / {run.seconds:g}s" if run.seconds is not None else ""
        line = f"{run.label}: {run.where()}  {elapsed:.1f}s{limit}"
        width = shutil.get_terminal_size((80, 24)).columns - 1    # a wrapped line cannot be redrawn in place
        run.stream.write("\r\033[K" + (line if len(line) <= width else "..." + line[len(line) - width + 3:]))
        run.stream.flush()
        run.last_draw = now
        run.drawn = True
