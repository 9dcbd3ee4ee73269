#!/usr/bin/env python3
"""reflet's BVH against Embree 4 (through embreex) and obvhs, on exactly the same rays.

Usage (from the repository root):

    bash bench/peers/run.sh bvh [--rays 1000000] [--repeats 3] [--write-docs]
    python3 bench/peers/bvh.py [--rays 1000000] [--repeats 3] [--write-docs]   (the same)

It sets up its own virtual environment (bench/peers/.venv: embreex, numpy), builds the Rust side
(`cargo build --release -p reflet-bench`), and for each mesh — the Stanford bunny from
../shared/data/Bunny.obj (skipped with a message when absent) and a generated 1 M-triangle
displaced cube-sphere — writes the triangles, 1 M primary rays from a camera and 1 M random rays
(`reflet-bvh-bench prepare`), times reflet and obvhs (`reflet-bvh-bench run`, one thread tracing),
then Embree on the same triangles and rays (rtcIntersect1 per ray from embreex's loop, one thread),
and checks the hits agree. With --write-docs it replaces the text between `<!-- bvh:begin -->` and
`<!-- bvh:end -->` in docs/benchmarks.md. Not part of the tests.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VENV = ROOT / "bench" / "peers" / ".venv"


def ensure_venv():
    """Re-runs this script inside bench/peers/.venv, creating it with embreex and numpy if needed."""
    python = VENV / "bin" / "python"
    if Path(sys.prefix).resolve() != VENV.resolve():
        if not python.exists():
            subprocess.check_call([sys.executable, "-m", "venv", str(VENV)])
        os.execv(str(python), [str(python), __file__, *sys.argv[1:]])
    # The venv may have been made by setup.sh for Mitsuba alone.
    try:
        import embreex  # noqa: F401
        import numpy  # noqa: F401
    except ImportError:
        subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", "embreex", "numpy"])


def embree(dir_, repeats):
    import numpy as np
    from embreex import rtcore as rtc
    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh

    raw = (dir_ / "mesh.bin").read_bytes()
    nv, nt = np.frombuffer(raw[:8], dtype="<u4")
    vertices = np.frombuffer(raw[8 : 8 + nv * 12], dtype="<f4").reshape(-1, 3).copy()
    indices = np.frombuffer(raw[8 + nv * 12 : 8 + nv * 12 + nt * 12], dtype="<u4").reshape(-1, 3).astype(np.int32)
    best_build = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        scene = rtcs.EmbreeScene(rtc.EmbreeDevice())
        TriangleMesh(scene, vertices, indices)
        # The build happens on the first query; a one-ray query forces it inside the timing.
        scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32), query="INTERSECT")
        best_build = min(best_build, time.perf_counter() - start)
    out = {"embree_build_s": best_build}
    for name in ("primary", "random"):
        rays = np.frombuffer((dir_ / f"{name}.bin").read_bytes()[8:], dtype="<f4").reshape(-1, 6)
        origins = np.ascontiguousarray(rays[:, :3])
        dirs = np.ascontiguousarray(rays[:, 3:])
        best = float("inf")
        for _ in range(repeats):
            # CPU time of this thread: the machine may be shared, and the ray loop is single-threaded.
            start = time.thread_time()
            res = scene.run(origins, dirs, output=True)
            best = min(best, time.thread_time() - start)
        t = np.where(res["primID"] >= 0, res["tfar"], np.inf).astype(np.float32)
        prim = res["primID"]
        ours = np.frombuffer((dir_ / f"reflet-{name}.bin").read_bytes(), dtype=np.dtype([("t", "<f4"), ("p", "<u4")]))
        our_hit = np.isfinite(ours["t"])
        their_hit = prim >= 0
        both = our_hit & their_hit
        # Hits agree when both find one at the same distance (to 1e-4 relative: different triangle
        # tests round differently) or both miss; a differing triangle at an equal distance is a tie.
        same_t = np.abs(ours["t"][both] - t[both]) <= 1e-4 * np.maximum(1.0, t[both])
        agree = int((~our_hit & ~their_hit).sum() + same_t.sum())
        out[f"{name}_embree_mrays"] = len(rays) / best / 1e6
        out[f"{name}_embree_hits"] = int(their_hit.sum())
        out[f"{name}_agree"] = agree
        out[f"{name}_same_triangle"] = int((ours["p"][both] == prim[both].astype(np.uint32)).sum())
    return out


def table(results, rays, repeats, cmd):
    lines = [
        f"Command: `{cmd}` (best of {repeats} runs; tracing on one thread, timed as that thread's CPU "
        f"time so other work on the machine does not count; builds in wall-clock time on the machine's "
        f"{results[0]['build_threads']} cores for all three; reflet and obvhs run the same watertight "
        "triangle test, so their rows compare hierarchies; each library returns every ray's distance and "
        "triangle into an array, reflet's triangle in its leaf order, which is what its renderer shades "
        "with, renumbered to the input's order after the timing for the comparison; reflet packets: the same "
        "rays 16 at a time, consecutive ones (neighbouring pixels for the primary set) in one packet, a "
        "packet traversal where they are coherent and one ray at a time where not, as the renderer traces "
        "them; its hits are checked equal to the one-ray ones bit for bit).",
        "",
        "| mesh | triangles | rays | Embree Mrays/s | reflet Mrays/s | reflet / Embree | reflet packets Mrays/s | packets / Embree | obvhs Mrays/s | hits (Embree / reflet) | agreeing rays |",
        "| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
    ]
    for r in results:
        for name in ("primary", "random"):
            e, o = r[f"{name}_embree_mrays"], r[f"{name}_reflet_mrays"]
            p = r[f"{name}_reflet_packet_mrays"]
            lines.append(
                f"| {r['mesh']} | {r['triangles']:,} | {rays:,} {name} | {e:.2f} | {o:.2f} | {o / e:.2f}× | "
                f"{p:.2f} | {p / e:.2f}× | "
                f"{r[f'{name}_obvhs_mrays']:.2f} | {r[f'{name}_embree_hits']:,} / {r[f'{name}_hits']:,} | "
                f"{r[f'{name}_agree'] / rays:.4%} |"
            )
    lines += [
        "",
        "| mesh | Embree build | reflet build | reflet / Embree | obvhs build | reflet BVH nodes (16-wide) | reflet BVH memory |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in results:
        lines.append(
            f"| {r['mesh']} | {r['embree_build_s'] * 1e3:.1f} ms | {r['reflet_build_s'] * 1e3:.1f} ms | "
            f"{r['reflet_build_s'] / r['embree_build_s']:.2f}× | {r['obvhs_build_s'] * 1e3:.1f} ms | "
            f"{r['reflet_nodes']:,} | {r['reflet_bytes'] / 2**20:.1f} MiB |"
        )
    return "\n".join(lines)


def main():
    ensure_venv()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rays", type=int, default=1_000_000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--write-docs", action="store_true")
    args = p.parse_args()
    subprocess.check_call(["cargo", "build", "--release", "-q", "-p", "reflet-bench"], cwd=ROOT)
    exe = ROOT / "target" / "release" / "reflet-bvh-bench"
    meshes = []
    shared = Path(os.environ.get("REFLET_SHARED_DATA", ROOT.parent / "shared" / "data"))
    bunny = shared / "Bunny.obj"
    if bunny.exists():
        meshes.append(("bunny", str(bunny)))
    else:
        print(f"SKIPPED the bunny: {bunny} is absent (put Bunny.obj in ../shared/data/)")
    meshes.append(("bumpy sphere", "bumpy:289"))
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, mesh in meshes:
            d = Path(tmp) / label.replace(" ", "-")
            subprocess.check_call([str(exe), "prepare", mesh, str(d), str(args.rays)], stdout=subprocess.DEVNULL)
            # Each library in its own process, as Embree is in this one: reflet first (its hits file
            # is what obvhs and Embree are compared with), then obvhs.
            ours = json.loads(subprocess.check_output([str(exe), "run", str(d), str(args.repeats), "reflet"]))
            ours.update(json.loads(subprocess.check_output([str(exe), "run", str(d), str(args.repeats), "obvhs"])))
            ours.update(embree(d, args.repeats))
            ours["mesh"] = label
            print(json.dumps(ours))
            results.append(ours)
    cmd = "bash bench/peers/run.sh bvh" + (f" --rays {args.rays}" if args.rays != 1_000_000 else "")
    text = table(results, args.rays, args.repeats, cmd)
    print(text)
    if args.write_docs:
        doc = ROOT / "docs" / "benchmarks.md"
        old = doc.read_text() if doc.exists() else "# Benchmarks\n"
        block = f"<!-- bvh:begin -->\n{text}\n<!-- bvh:end -->"
        if "<!-- bvh:begin -->" in old:
            head, rest = old.split("<!-- bvh:begin -->", 1)
            _, tail = rest.split("<!-- bvh:end -->", 1)
            new = head + block + tail
        else:
            new = old.rstrip("\n") + "\n\n## BVH against Embree and obvhs\n\n" + block + "\n"
        doc.parent.mkdir(exist_ok=True)
        doc.write_text(new)
        print(f"wrote {doc}")


if __name__ == "__main__":
    main()
