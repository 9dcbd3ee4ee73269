"""Progress of a render: a tqdm bar (terminal or Jupyter) when tqdm is installed, else a plain line."""

from __future__ import annotations

import sys
import time
from typing import Callable

Callback = Callable[[int, int], object]


class _Plain:
    """`render [=====     ] 3/8 passes, 1.2 s` rewritten in place on stderr."""

    def __init__(self, total: int) -> None:
        self.total = max(total, 1)
        self.start = time.monotonic()
        self.stream = sys.stderr

    def __call__(self, done: int, total: int) -> None:
        width = 30
        filled = width * done // max(total, 1)
        elapsed = time.monotonic() - self.start
        self.stream.write(f"\rrender [{'=' * filled}{' ' * (width - filled)}] {done}/{total} passes, {elapsed:.1f} s")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


class _Tqdm:
    def __init__(self, total: int) -> None:
        from tqdm.auto import tqdm

        self.bar = tqdm(total=total, unit="pass", desc="render", leave=False)
        self.done = 0

    def __call__(self, done: int, total: int) -> None:
        if self.bar.total != total:
            self.bar.total = total
            self.bar.refresh()
        if done > self.done:
            self.bar.update(done - self.done)
            self.done = done

    def close(self) -> None:
        self.bar.close()


def bar(total: int):
    """A progress display for ``total`` passes, with ``(done, total)`` calls and ``close()``."""
    try:
        return _Tqdm(total)
    except ImportError:
        return _Plain(total)
