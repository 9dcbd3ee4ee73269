#!/usr/bin/env python3
"""A/B timing of two reflet binaries (or of one binary with two sets of options) on the same scenes.

    python3 bench/ab.py OLD NEW SCENE... [--rounds 5] [--threads 1] [--spp N] [--a-args "..."] [--b-args "..."]

Runs are alternated (A, B, A, B, ...) so that a change in the machine's load hits both sides alike, and
each run's CPU time (user + system, from the kernel's accounting of the child process) is recorded: on
a shared machine the CPU time of a single-threaded render moves far less than its wall-clock time. For
each scene it prints the minimum and the median CPU seconds of each side and the ratio B/A of the
minima and of the medians, with the spread of the ratio over the rounds (min–max of B_i/A_i), which is
the measurement's noise. OLD and NEW may be the same binary with different --a-args/--b-args (e.g.
--b-args "--aov albedo,normal,depth" measures what the AOVs cost).
"""

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


def cpu_seconds(cmd: list[str]) -> float:
    """The CPU time of running `cmd` to completion (user + system of the child)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", help="binary A (the reference)")
    p.add_argument("b", help="binary B")
    p.add_argument("scenes", nargs="+")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--spp", type=int)
    p.add_argument("--a-args", default="")
    p.add_argument("--b-args", default="")
    args = p.parse_args()
    out = Path(tempfile.mkdtemp(prefix="reflet-ab-"))
    print(f"A = {args.a} {args.a_args}\nB = {args.b} {args.b_args}\n{args.rounds} rounds, {args.threads} thread(s)")
    print(f"{'scene':34} {'A min':>7} {'B min':>7} {'B/A min':>8} {'B/A med':>8}  B_i/A_i range")
    for scene in args.scenes:
        common = ["render", scene, "--quiet", "--threads", str(args.threads)]
        if args.spp:
            common += ["--spp", str(args.spp)]
        times = {"a": [], "b": []}
        for _ in range(args.rounds):
            for side in ("a", "b"):
                binary = getattr(args, side)
                extra = getattr(args, f"{side}_args").split()
                times[side].append(cpu_seconds([binary, *common, "-o", str(out / f"{side}.png"), *extra]))
        a, b = times["a"], times["b"]
        ratios = [y / x for x, y in zip(a, b)]
        name = Path(scene).stem
        print(
            f"{name:34} {min(a):7.3f} {min(b):7.3f} {min(b) / min(a):8.3f} "
            f"{statistics.median(b) / statistics.median(a):8.3f}  {min(ratios):.3f}–{max(ratios):.3f}",
            flush=True,
        )
    for f in out.iterdir():
        f.unlink()
    out.rmdir()
    return 0


if __name__ == "__main__":
    sys.exit(main())
