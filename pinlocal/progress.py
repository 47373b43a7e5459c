"""Progress bars for long work (minors, corpus runs, curve tracing), on a terminal only.

One function, :func:`progress`, wraps an iterable.  The bar is drawn on
stderr only when stderr is a terminal, so JSON on stdout, pipes, log files
and CI output are never touched.  No dependency: a carriage-return line.

Set ``PINLOCAL_PROGRESS=0`` to silence it on a terminal too.
"""
from __future__ import annotations

import os
import sys
import time
from typing import Iterable, Iterator, TextIO, TypeVar

from .budget import checkpoint

__all__ = ["progress"]

T = TypeVar("T")

_MIN_INTERVAL = 0.1   # seconds between redraws: redrawing is cheap but not free


def _enabled(stream: TextIO) -> bool:
    if os.environ.get("PINLOCAL_PROGRESS", "1") == "0":
        return False
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):   # closed or exotic streams
        return False


def _line(desc: str, done: int, total: int | None, elapsed: float) -> str:
    head = f"{desc}: " if desc else ""
    if total:
        frac = min(1.0, done / total)
        width = 24
        filled = int(round(frac * width))
        bar = "#" * filled + "-" * (width - filled)
        return f"\r{head}[{bar}] {done}/{total} {elapsed:5.1f}s"
    return f"\r{head}{done} {elapsed:5.1f}s"


def progress(iterable: Iterable[T], total: int | None = None, desc: str = "",
             stream: TextIO | None = None) -> Iterator[T]:
    """Yield the items of ``iterable``, drawing a progress bar on stderr if it is a terminal.

    Parameters
    ----------
    iterable : iterable
    total : int, optional
        Number of items (default: ``len(iterable)`` when it has one).
    desc : str
        Short label printed before the bar.
    stream : text stream, optional
        Where to draw (default ``sys.stderr``); nothing is drawn unless it is a tty.

    Examples
    --------
    >>> sum(progress(range(4), desc="demo"))   # not a terminal under doctest: no output
    6
    """
    stream = sys.stderr if stream is None else stream
    if total is None:
        try:
            total = len(iterable)  # type: ignore[arg-type]
        except TypeError:
            total = None
    if not _enabled(stream):
        for i, item in enumerate(iterable):
            checkpoint(desc or "item", i + 1)      # cooperative --max-seconds (pinlocal.budget)
            yield item
        return
    start = last = time.monotonic()
    done = 0
    stream.write(_line(desc, 0, total, 0.0))
    stream.flush()
    try:
        for item in iterable:
            checkpoint(desc or "item", done + 1)
            yield item
            done += 1
            now = time.monotonic()
            if now - last >= _MIN_INTERVAL or (total is not None and done == total):
                stream.write(_line(desc, done, total, now - start))
                stream.flush()
                last = now
    finally:
        stream.write(_line(desc, done, total, time.monotonic() - start) + "\n")
        stream.flush()
