"""What the benchmark scripts under bench/ share: how busy the machine is, and writing a script's
section of docs/benchmarks.md between its markers."""

from __future__ import annotations

import time
from pathlib import Path


def cpu_busy(seconds: float = 1.0) -> float:
    """The fraction of the CPU (all cores) that was busy over the next ``seconds``, from /proc/stat."""

    def read():
        v = [int(x) for x in open("/proc/stat").readline().split()[1:]]
        return sum(v), v[3] + v[4]

    t0, i0 = read()
    time.sleep(seconds)
    t1, i1 = read()
    return 1.0 - (i1 - i0) / max(t1 - t0, 1)


def write_section(doc: Path, begin: str, end: str, section: str, heading: str | None = None) -> None:
    """Replaces the text from ``begin`` to ``end`` in ``doc`` by ``section`` (which holds both markers),
    or appends it (after ``heading``, if given) when the markers are not there yet."""
    text = doc.read_text()
    if begin in text:
        text = text[: text.index(begin)] + section + text[text.index(end) + len(end) :]
    else:
        text = text.rstrip() + "\n\n" + (heading + "\n\n" if heading else "") + section + "\n"
    doc.write_text(text)
