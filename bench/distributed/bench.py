"""reflet.distributed against the local render (`bash bench/distributed/run.sh`).

The Cornell box (scenes/cornell.toml) at 400 × 400 and 1024 spp (64 passes of 16 samples):

- locally, `scene.render(threads=1)` and `scene.render(threads=2)`;
- on a `LocalCluster` of 1 worker process (1 thread) and of 2 (1 thread each), `reflet.distributed.render`
  with 4 tasks per worker, the cluster started and the workers' scene opened beforehand by an untimed
  render (as on a cluster that renders more than one image), the merge of the 64 passes' sums on the
  client included;

alternating local and distributed runs (the machine is shared), minimum and median of `--runs`. Then the
per-task overhead: a 16 × 16 box of 1024 spp (so that the bytes moved are negligible) rendered on one
worker as 64 tasks of one pass and as 1 task of 64, (t64 − t1) / 63.

Writes its results between `<!-- distributed:begin -->` and `<!-- distributed:end -->` in
docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import datetime
import os
import statistics
import subprocess
import time
from pathlib import Path

import distributed

import reflet
import reflet.distributed as rd

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "benchmarks.md"
BEGIN, END = "<!-- distributed:begin -->", "<!-- distributed:end -->"


def cpu_busy(seconds: float = 1.0) -> float:
    def read():
        v = [int(x) for x in open("/proc/stat").readline().split()[1:]]
        return sum(v), v[3] + v[4]

    t0, i0 = read()
    time.sleep(seconds)
    t1, i1 = read()
    return 1.0 - (i1 - i0) / max(t1 - t0, 1)


def timed(f) -> float:
    start = time.perf_counter()
    f()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--spp", type=int, default=1024)
    parser.add_argument("--size", type=int, default=400)
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()
    busy_before = cpu_busy()
    scene = reflet.load(REPO / "scenes" / "cornell.toml")
    scene.update({"render.width": args.size, "render.height": args.size})
    spp = args.spp
    rows = []
    for workers in (1, 2):
        cluster = distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
        )
        client = distributed.Client(cluster)
        tasks = 4 * workers
        rd.render(scene, client, spp=16, tasks=workers)  # untimed: the workers open the scene
        local, dist, same = [], [], True
        for _ in range(args.runs):
            image = None

            def run_local():
                nonlocal image
                image = scene.render(spp=spp, threads=workers)

            local.append(timed(run_local))
            out = {}
            dist.append(timed(lambda: out.setdefault("image", rd.render(scene, client, spp=spp, tasks=tasks))))
            same = same and out["image"].tobytes() == image.tobytes()
        overhead = None
        if workers == 1:
            tiny = reflet.load(REPO / "scenes" / "cornell.toml")
            tiny.update({"render.width": 16, "render.height": 16})
            rd.render(tiny, client, spp=spp, tasks=1)
            t1 = min(timed(lambda: rd.render(tiny, client, spp=spp, tasks=1)) for _ in range(3))
            t64 = min(timed(lambda: rd.render(tiny, client, spp=spp, tasks=64)) for _ in range(3))
            overhead = (t64 - t1) / 63
        client.close()
        cluster.close()
        rows.append((workers, tasks, local, dist, same, overhead))
    busy_after = cpu_busy()

    med = statistics.median
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=REPO).stdout.strip()
    mb = 64 * args.size * args.size * 24 / 1e6
    lines = [
        BEGIN,
        "## Distributed rendering: `reflet.distributed` on a Dask LocalCluster against the local render",
        "",
        f"Produced by `bash bench/distributed/run.sh --runs {args.runs}` on "
        f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, commit {commit}, `nproc` = {os.cpu_count()}. "
        f"The Cornell box at {args.size} × {args.size}, {spp} spp ({spp // 16} passes; {mb:.0f} MB of pass sums "
        "moved to the client per render). Local and distributed runs alternate; minimum and [median] of "
        f"{args.runs}. Other work kept {busy_before:.0%} of the CPU busy just before the run and {busy_after:.0%} "
        "just after.",
        "",
        "| workers × threads | tasks | local render, same threads (s) | distributed (s) | distributed / local | same bytes |",
        "| --- | ---: | ---: | ---: | ---: | --- |",
    ]
    for workers, tasks, local, dist, same, _ in rows:
        lines.append(
            f"| {workers} × 1 | {tasks} | {min(local):.2f} [{med(local):.2f}] | {min(dist):.2f} [{med(dist):.2f}] "
            f"| {min(dist) / min(local):.3f} [{med(dist) / med(local):.3f}] | {'yes' if same else 'NO'} |"
        )
    overhead = rows[0][5]
    lines += [
        "",
        f"Per-task overhead (one worker, a 16 × 16 box of {spp} spp as 64 tasks of one pass against 1 task of 64; "
        f"minimum of 3): **{overhead * 1e3:.1f} ms per task**.",
        "",
        END,
    ]
    section = "\n".join(lines)
    print(section)
    if not args.no_doc:
        text = DOC.read_text()
        if BEGIN in text:
            text = text[: text.index(BEGIN)] + section + text[text.index(END) + len(END) :]
        else:
            text = text.rstrip() + "\n\n" + section + "\n"
        DOC.write_text(text)


if __name__ == "__main__":
    main()
