"""reflet from Python against the CLI and Mitsuba 3, and Material.eval against the Rust criterion figure.

What it measures, on 2 threads, alternating the contenders run by run (the machine is shared):

- the seed's Figure 1 (600x400, 32 spp, direct lighting) and the Cornell box (400x400, 64 spp, path
  tracing): the CLI as a whole process (`reflet render SCENE -o OUT.exr --quiet --threads 2`: start-up,
  loading, rendering, the EXR written); Python doing the same in a warm interpreter (`reflet.load`,
  `scene.render(threads=2)`, `reflet.write_image` of the EXR) and `scene.render` alone; Mitsuba 3's warm
  `mi.render` of the same scene (bench/peers' translations: seed_figures.py, cornell.py; `llvm_ad_rgb`,
  the kernels compiled by one untimed render), with the conversion to numpy;
- `Material.eval` on 10^6 direction pairs (float32, contiguous), per call, on one thread
  (RAYON_NUM_THREADS=1, in a subprocess) and on two, against criterion's eval figure for the same model
  (`cargo bench -p reflet-microbench --bench bsdf`, 256 calls per iteration, one thread).

Writes its results between `<!-- python:begin -->` and `<!-- python:end -->` in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
sys.path.insert(0, str(REPO / "bench" / "peers"))
sys.path.insert(0, str(REPO / "bench"))

import reflet  # noqa: E402
from benchdoc import cpu_busy, write_section  # noqa: E402

DOC = REPO / "docs" / "benchmarks.md"
CLI = REPO / "target" / "release" / "reflet"
BEGIN, END = "<!-- python:begin -->", "<!-- python:end -->"
THREADS = 2

# The models timed, as criterion's bench names them (bench/micro/benches/bsdf.rs) and as Materials.
GOLD = [1.0, 0.85, 0.57]
MODELS = {
    "lambert": dict(type="lambert", reflectance=[0.9, 0.5, 0.2]),
    "cook-torrance seed": dict(
        type="cook-torrance", diffuse=GOLD, specular=GOLD, roughness=0.3, diffuse_sigma=0.3, metalness=0.5,
        multiscatter=False,
    ),
    "conductor gold": dict(type="conductor", metal="gold", roughness=0.3),
}


def time_cli(scene: Path, out: Path) -> float:
    start = time.perf_counter()
    subprocess.run([str(CLI), "render", str(scene), "-o", str(out), "--quiet", "--threads", str(THREADS)], check=True)
    return time.perf_counter() - start


def time_python(scene: Path, out: Path) -> tuple[float, float]:
    start = time.perf_counter()
    s = reflet.load(scene)
    r0 = time.perf_counter()
    image = s.render(threads=THREADS)
    r1 = time.perf_counter()
    reflet.write_image(out, image)
    return time.perf_counter() - start, r1 - r0


def mitsuba_scenes():
    import mitsuba as mi

    import cornell
    import seed_figures as common

    common.set_up_mitsuba()
    fig1 = next(f for f in common.FIGURES if f.slug == "fig1-lambert")
    seed_scene = mi.load_dict(common.mitsuba_scene_dict(fig1.sphere_bsdf))
    box = mi.load_dict(cornell.mitsuba_scene_dict(cornell.load_scene(), "independent", 64))

    def fig1_render():
        return common.mitsuba_render(seed_scene)

    def box_render():
        return np.array(mi.render(box, spp=64, seed=0))

    return {"fig1": fig1_render, "cornell": box_render}


def time_call(f) -> float:
    start = time.perf_counter()
    f()
    return time.perf_counter() - start


def eval_ns_per_call(name: str, threads: int | None, reuse: bool, n: int = 1_000_000, runs: int = 7) -> float:
    """Material.eval on n pairs, ns per call, minimum of runs (in a subprocess for RAYON_NUM_THREADS),
    into a new array each call or (reuse) into one given as `out=`."""
    code = f"""
import time, numpy as np, reflet
rng = np.random.default_rng(1)
def hemi(n):
    v = rng.normal(size=(n, 3)); v[:, 2] = np.abs(v[:, 2])
    return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)
wo, wi = hemi({n}), hemi({n})
m = reflet.Material(**{MODELS[name]!r})
out = np.empty((len(wo), 3), np.float32) if {reuse!r} else None
m.eval(wo, wi, out)
best = min((lambda t: (m.eval(wo, wi, out), time.perf_counter() - t)[1])(time.perf_counter()) for _ in range({runs}))
print(best / {n} * 1e9)
"""
    env = dict(os.environ)
    if threads:
        env["RAYON_NUM_THREADS"] = str(threads)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return float(out.stdout.strip())


def criterion_ns_per_call() -> dict[str, float]:
    """criterion's eval figures (ns per call: the iteration's time / 256)."""
    names = "|".join(re.escape(n) for n in MODELS)
    out = subprocess.run(
        ["cargo", "bench", "--locked", "-p", "reflet-microbench", "--bench", "bsdf", "--", f"^({names})/eval$"],
        capture_output=True, text=True, cwd=REPO, check=True,
    ).stdout
    result = {}
    unit = {"ns": 1.0, "µs": 1e3, "us": 1e3, "ms": 1e6}
    for name in MODELS:
        m = re.search(re.escape(name) + r"/eval\s+time:\s+\[\S+ \S+ (\S+) (\S+)", out)
        if m:
            result[name] = float(m.group(1)) * unit[m.group(2)] / 256
    return result


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()
    busy_before = cpu_busy()
    scenes = {"fig1": REPO / "scenes/seed/fig1-lambert.toml", "cornell": REPO / "scenes/cornell.toml"}
    titles = {"fig1": "Figure 1 (600×400, 32 spp, direct)", "cornell": "Cornell box (400×400, 64 spp, path)"}
    mitsuba = mitsuba_scenes()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for key, path in scenes.items():
            time_cli(path, out / "cli.exr")  # untimed: the file cache
            time_python(path, out / "py.exr")
            mitsuba[key]()  # compiles Mitsuba's kernels
            cli, py, py_render, mts = [], [], [], []
            for _ in range(args.runs):
                cli.append(time_cli(path, out / "cli.exr"))
                total, render = time_python(path, out / "py.exr")
                py.append(total)
                py_render.append(render)
                mts.append(time_call(mitsuba[key]))
            same = (out / "cli.exr").read_bytes() == (out / "py.exr").read_bytes()
            rows.append((titles[key], cli, py, py_render, mts, same))
    evals = {
        name: (eval_ns_per_call(name, 1, False), eval_ns_per_call(name, 1, True), eval_ns_per_call(name, None, True))
        for name in MODELS
    }
    crit = criterion_ns_per_call()
    busy_after = cpu_busy()

    med = statistics.median
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=REPO).stdout.strip()
    lines = [
        BEGIN,
        "## Python: `import reflet` against the CLI and Mitsuba 3",
        "",
        f"Produced by `bash bench/python/run.sh --runs {args.runs}` on "
        f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, commit {commit}, `nproc` = {os.cpu_count()}. "
        f"Other work kept {busy_before:.0%} of the CPU busy just before the run and {busy_after:.0%} just after; "
        "the contenders alternate run by run so that such load weighs on all alike (medians, and in brackets the "
        "fastest run). 2 threads each.",
        "",
        "| scene | CLI, whole process (s) | Python load + render + EXR (s) | Python `render` (s) | Mitsuba warm `mi.render` (s) | Python / CLI | Python render / Mitsuba | same EXR bytes |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for title, cli, py, py_render, mts, same in rows:
        lines.append(
            f"| {title} | {med(cli):.3f} [{min(cli):.3f}] | {med(py):.3f} [{min(py):.3f}] | {med(py_render):.3f} [{min(py_render):.3f}] "
            f"| {med(mts):.3f} [{min(mts):.3f}] | {med(py) / med(cli):.2f} [{min(py) / min(cli):.2f}] "
            f"| {med(py_render) / med(mts):.2f} [{min(py_render) / min(mts):.2f}] | {'yes' if same else 'NO'} |"
        )
    lines += [
        "",
        "`Material.eval` on 10⁶ float32 direction pairs (one call; minimum of 7), into a new array each call "
        "and into one reused through `out=`, against criterion's `eval` "
        "(`cargo bench -p reflet-microbench --bench bsdf`, one thread, ns per call = iteration / 256):",
        "",
        "| model | criterion (ns/call) | Python, new array, 1 thread (ns/call) | ratio | Python, `out=`, 1 thread (ns/call) | ratio | Python, `out=`, 2 threads (ns/call) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name, (fresh, reused, two) in evals.items():
        c = crit.get(name)
        r1, r2, cs = (f"{fresh / c:.2f}", f"{reused / c:.2f}", f"{c:.2f}") if c else ("-", "-", "-")
        lines.append(f"| {name} | {cs} | {fresh:.2f} | {r1} | {reused:.2f} | {r2} | {two:.2f} |")
    lines += ["", END]
    section = "\n".join(lines)
    print(section)
    if not args.no_doc:
        write_section(DOC, BEGIN, END, section)


if __name__ == "__main__":
    main()
