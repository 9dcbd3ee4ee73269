"""reflet.distributed against the local render (`bash bench/distributed/run.sh`).

The Cornell box (scenes/cornell.toml) at 400 × 400 and 1024 spp (64 passes of 16 samples):

- locally, `scene.render(threads=1)` and `scene.render(threads=2)`;
- on a `LocalCluster` of 1 worker process (1 thread) and of 2 (1 thread each), `reflet.distributed.render`
  with 4 tasks per worker, the cluster started and the workers' scene opened beforehand by an untimed
  render (as on a cluster that renders more than one image), the merge of the 64 passes' sums on the
  client included;

alternating local and distributed runs (the machine is shared), minimum and median of `--runs`. Then the
per-task overhead: a 4 × 4 box of 1024 spp (so that rendering and the bytes moved are negligible)
rendered on one worker as 64 tasks of one pass and as 1 task of 64, (t64 − t1) / 63, minimum of 5.

Writes its results between `<!-- distributed:begin -->` and `<!-- distributed:end -->` in
docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import datetime
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import distributed
import numpy as np

import reflet
import reflet.distributed as rd

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "bench"))
from benchdoc import cpu_busy, write_section  # noqa: E402
DOC = REPO / "docs" / "benchmarks.md"
BEGIN, END = "<!-- distributed:begin -->", "<!-- distributed:end -->"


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
            tiny.update({"render.width": 4, "render.height": 4})
            rd.render(tiny, client, spp=1024, tasks=1)
            t1 = min(timed(lambda: rd.render(tiny, client, spp=1024, tasks=1)) for _ in range(5))
            t64 = min(timed(lambda: rd.render(tiny, client, spp=1024, tasks=64)) for _ in range(5))
            overhead = (t64 - t1) / 63
        client.close()
        cluster.close()
        rows.append((workers, tasks, local, dist, same, overhead))
    busy_after = cpu_busy()

    med = statistics.median
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=REPO).stdout.strip()
    passes = reflet._reflet.pass_layout(spp)[0]
    mb = passes * args.size * args.size * 24 / 1e6
    lines = [
        BEGIN,
        "## Distributed rendering: `reflet.distributed` on a Dask LocalCluster against the local render",
        "",
        f"Produced by `bash bench/distributed/run.sh --runs {args.runs}` on "
        f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, commit {commit}, `nproc` = {os.cpu_count()}. "
        f"The Cornell box at {args.size} × {args.size}, {spp} spp ({passes} passes; {mb:.0f} MB of pass sums "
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
        f"Per-task overhead (one worker, a 4 × 4 box of 1024 spp as 64 tasks of one pass against 1 task of 64; "
        f"minimum of 5): **{overhead * 1e3:.1f} ms per task**.",
        "",
        END,
    ]
    section = "\n".join(lines)
    print(section)
    model = scaling_model(min(rows[0][2]) / (args.size * args.size * spp), overhead)
    print(model)
    if not args.no_doc:
        write_section(DOC, BEGIN, END, section)
        doc = REPO / "docs" / "distributed.md"
        text = doc.read_text()
        a, b = "<!-- model:begin -->", "<!-- model:end -->"
        doc.write_text(text[: text.index(a) + len(a)] + "\n" + model + "\n" + text[text.index(b) :])


def add_seconds_4k() -> float:
    """The client's add of one 4K pass of sums into the film (numpy, in place), minimum of 5."""
    a = np.zeros((2160, 3840, 3))
    b = np.random.default_rng(0).random((2160, 3840, 3))

    def add():
        a.__iadd__(b)

    return min(timed(add) for _ in range(5))


def scaling_model(per_sample: float, overhead: float) -> str:
    """The model of docs/distributed.md: a 4K, 4096-spp Cornell box on N one-thread workers."""
    w, h, spp, passes = 3840, 2160, 4096, 256
    work = w * h * spp * per_sample
    pass_bytes = w * h * 24
    link = 1.25e9  # 10 Gbit/s at the client
    add = add_seconds_4k()
    transfer = max(passes * pass_bytes / link, passes * add)
    lines = [
        f"Measured: {per_sample * 1e9:.0f} ns per sample per thread (the 1-thread local render above), "
        f"{overhead * 1e3:.1f} ms of overhead per task, {add * 1e3:.0f} ms for the client to add one 4K pass "
        f"(numpy, in place). The render is {w * h * spp / 1e9:.1f} G samples: **{work / 3600:.1f} h on one "
        f"thread**, in {passes} passes of {pass_bytes / 1e6:.0f} MB of sums each ({passes * pass_bytes / 1e9:.0f} GB "
        "moved in all). Assumed: one-thread workers like this machine's cores, a 10 Gbit/s link at the client "
        f"(the passes' bytes then take {passes * pass_bytes / link:.0f} s), 4 tasks per worker, at most one "
        "task per pass, transfer overlapping rendering.",
        "",
        "| workers | tasks | busy workers | rendering (s) | task overhead (s) | client link + adds (s) | model time | speed-up |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for n in (1, 16, 64, 1000):
        tasks = min(4 * n, passes)
        busy = min(n, tasks)
        per_worker = -(-tasks // busy)
        rendering = work / tasks * per_worker
        over = overhead * per_worker
        total = max(rendering + over, transfer)
        lines.append(
            f"| {n} | {tasks} | {busy} | {rendering:.0f} | {over:.2f} | {transfer:.0f} | "
            f"{total / 60:.1f} min | {work / total:.0f}× |"
        )
    lines += [
        "",
        "Up to a few hundred workers the time falls as 1/N (the per-task overhead is negligible against "
        "minutes of rendering per task). Two walls come next: a render cannot use more workers than it has "
        f"passes ({passes} here; 1000 workers leave {1000 - passes} idle), and every pass's sums cross the "
        f"client's link, {transfer:.0f} s at 10 Gbit/s, which would bound the time from about "
        f"{work / max(transfer, 1e-9):.0f} busy workers on (or far sooner with workers of many cores). Both are what merging by tiles on the workers and splitting "
        "passes by rows (\"What is not built\") remove.",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
