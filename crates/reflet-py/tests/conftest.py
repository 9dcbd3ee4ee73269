"""Shared helpers of the Python suite: where the repository and the CLI are, small scenes."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(os.environ.get("REFLET_REPO", Path(__file__).resolve().parents[3]))
CLI = Path(os.environ.get("REFLET_CLI", REPO / "target" / "release" / "reflet"))
SCENES = REPO / "scenes"


def cli(*args: str, check: bool = True, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Runs the command line, as the comparison every test makes."""
    if not CLI.exists():
        pytest.fail(f"{CLI} is missing: build it with `cargo build --release -p reflet-cli`")
    return subprocess.run([str(CLI), *args], capture_output=True, text=True, check=check, cwd=cwd)


def small_copy(src: Path, dst_dir: Path, width: int, height: int, spp: int, name: str | None = None) -> Path:
    """The scene file ``src`` with a smaller [render] (its other files must not be relative)."""
    text = src.read_text()
    import re

    for key, value in (("width", width), ("height", height), ("spp", spp)):
        text, n = re.subn(rf"(?m)^{key}\s*=\s*\d+", f"{key} = {value}", text, count=1)
        assert n == 1, f"{src}: no {key} line"
    out = dst_dir / (name or src.name)
    out.write_text(text)
    return out
