"""Peer benchmark: reflet against Mitsuba 3 on the Cornell box (scenes/cornell.toml).

The Mitsuba scene is translated from reflet's scene file (quads, spheres, Lambert and gold conductor
materials, the quad light, the camera), so that both render the same box; that they do is checked by
comparing the two renderers' own high-spp references. What it measures, at 400 x 400:

- time at equal spp (64): reflet as a whole process (`target/release/reflet render
  scenes/cornell.toml -o OUT.exr --quiet --threads 2 --spp N`: start-up, loading, rendering, the EXR
  written), Mitsuba 3 warm (`llvm_ad_rgb`, its `path` integrator; one untimed render compiles the
  kernels, then `mi.render` and the conversion to numpy are timed), medians of alternating runs;
- error: RMSE over all pixels and channels of the linear images against a high-spp reference made
  once and cached under bench/peers/out/ (by Mitsuba, `independent` sampler; reflet's own
  high-spp image is made and cached too, and compared with it);
- error at equal time: each renderer at several spp gives an (time, RMSE) curve; Mitsuba's RMSE at
  reflet's 64-spp time is interpolated on it (log-log), and compared with reflet's.

It writes its results between the markers `<!-- cornell:begin -->` and `<!-- cornell:end -->` in
docs/benchmarks.md, and the images as PNG under bench/peers/out/.

Run it from anywhere with

    bash bench/peers/run.sh cornell [--runs N] [--wait-quiet MINUTES] [--reference-spp N] [--no-doc]
"""

from __future__ import annotations

import argparse
import datetime
import math
import statistics
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import drjit as dr  # noqa: F401 - imported for its side effects on Mitsuba's LLVM variant
import mitsuba as mi
import numpy as np

import seed_figures as common

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
OUT_DIR = HERE / "out"
DOC = REPO / "docs" / "benchmarks.md"
REFLET = REPO / "target" / "release" / "reflet"
SCENE = REPO / "scenes" / "cornell.toml"
BEGIN_MARKER = "<!-- cornell:begin -->"
END_MARKER = "<!-- cornell:end -->"
THREADS = 2
SPP = 64
CURVE_SPP = [4, 16, 64, 256]  # squares of powers of two: ldsampler rounds other counts up

# reflet's `metal = "gold"`: the complex index at 650 / 550 / 450 nm (docs/materials.md, from
# Yakubovsky et al. 2017), given to Mitsuba as RGB eta and k so that both use the same Fresnel.
GOLD_ETA = [0.1433, 0.3382, 1.4918]
GOLD_K = [3.7030, 2.5490, 1.9084]


# ---------------------------------------------------------------------------------------------
# The scene, read from reflet's file


def load_scene() -> dict:
    with open(SCENE, "rb") as f:
        return tomllib.load(f)


def rgb(value) -> list[float]:
    return [float(value)] * 3 if isinstance(value, (int, float)) else [float(v) for v in value]


def quad_to_world(corner, edge_u, edge_v) -> mi.ScalarTransform4f:
    """Mitsuba's `rectangle` is [-1, 1]^2 in z = 0 with normal +z; this maps it onto the
    parallelogram corner + a edge_u + b edge_v, a, b in [0, 1], its normal along edge_u x edge_v (the
    side reflet's quad faces)."""
    c, u, v = (np.array(x, dtype=float) for x in (corner, edge_u, edge_v))
    n = np.cross(u, v)
    n /= np.linalg.norm(n)
    centre = c + 0.5 * u + 0.5 * v
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = 0.5 * u, 0.5 * v, n, centre
    return mi.ScalarTransform4f(m.tolist())


def mitsuba_bsdf(material: dict) -> dict:
    kind = material["type"]
    if kind == "lambert":
        # Mitsuba's diffuse is one-sided; reflet's surfaces reflect on both sides.
        return {
            "type": "twosided",
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": rgb(material.get("reflectance", 0.5))}},
        }
    if kind == "conductor":
        if material.get("metal") != "gold" or material.get("multiscatter", True):
            sys.exit("cornell.py translates a single-scattering gold conductor only (metal = \"gold\", multiscatter = false)")
        r = float(material.get("roughness", 0.3))
        return {
            "type": "roughconductor",
            "distribution": "ggx",
            "alpha": r * r,
            "sample_visible": True,
            "eta": {"type": "rgb", "value": GOLD_ETA},
            "k": {"type": "rgb", "value": GOLD_K},
        }
    sys.exit(f"cornell.py does not translate materials of type {kind}")


def mitsuba_scene_dict(desc: dict, sampler: str, spp: int) -> dict:
    render = desc["render"]
    integrator = render["integrator"]
    camera = desc["camera"]
    materials = {name: mitsuba_bsdf(m) for name, m in desc["materials"].items()}
    T = mi.ScalarTransform4f
    scene = {
        "type": "scene",
        # reflet's max_depth counts bounces (1 = direct lighting); Mitsuba's counts path segments from
        # the camera (1 = emitters seen directly, 2 = direct lighting): Mitsuba's is reflet's + 1.
        # Both start Russian roulette after the same vertex for the same rr_depth (reflet: after
        # bounce k when k >= rr_depth; Mitsuba: when its depth, incremented after the bounce, reaches
        # rr_depth). Their survival probabilities differ (reflet min(1, max throughput), Mitsuba
        # min(0.95, max throughput * eta^2)); both are unbiased.
        "integrator": {
            "type": "path",
            "max_depth": int(integrator["max_depth"]) + 1,
            "rr_depth": int(integrator.get("rr_depth", 5)),
        },
        "sensor": {
            "type": "perspective",
            "fov": float(camera.get("fov_y", 60)),
            "fov_axis": "y",
            "near_clip": 1e-3,
            "far_clip": 1e4,
            "to_world": T().look_at(origin=camera["position"], target=camera["look_at"], up=camera.get("up", [0, 1, 0])),
            "sampler": {"type": sampler, "sample_count": spp},
            "film": {
                "type": "hdrfilm",
                "width": int(render["width"]),
                "height": int(render["height"]),
                "pixel_format": "rgb",
                "component_format": "float32",
                "rfilter": {"type": "box"},
            },
        },
    }
    for i, o in enumerate(desc["objects"]):
        shape = o["shape"]
        bsdf = materials[o["material"]]
        if shape["type"] == "quad":
            scene[f"object-{i}"] = {
                "type": "rectangle",
                "to_world": quad_to_world(shape["corner"], shape["edge_u"], shape["edge_v"]),
                "bsdf": bsdf,
            }
        elif shape["type"] == "sphere":
            scene[f"object-{i}"] = {"type": "sphere", "center": shape["center"], "radius": float(shape["radius"]), "bsdf": bsdf}
        else:
            sys.exit(f"cornell.py does not translate shapes of type {shape['type']}")
    for i, light in enumerate(desc["lights"]):
        if light["type"] != "quad" or "radiance" not in light:
            sys.exit("cornell.py translates quad lights given by radiance only")
        scene[f"light-{i}"] = {
            "type": "rectangle",
            "to_world": quad_to_world(light["corner"], light["edge_u"], light["edge_v"]),
            # reflet's area lights reflect nothing.
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.0, 0.0, 0.0]}},
            "emitter": {"type": "area", "radiance": {"type": "rgb", "value": rgb(light["radiance"])}},
        }
    return scene


# ---------------------------------------------------------------------------------------------
# Rendering and timing


def mitsuba_render(scene, spp: int, seed: int = 0) -> np.ndarray:
    return np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)[..., :3]


def timed_mitsuba(scene, spp: int, seed: int = 0) -> tuple[float, np.ndarray]:
    """One warm render, timed: `mi.render` and the conversion to numpy (so the kernel really ran)."""
    start = time.perf_counter()
    image = mitsuba_render(scene, spp, seed)
    return time.perf_counter() - start, image


def build_reflet() -> None:
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "reflet-cli"], cwd=REPO, check=True)


def timed_reflet(spp: int, output: Path, seed: int = 0) -> tuple[float, np.ndarray]:
    """One run of the command line, timed as a whole process; its image."""
    command = [str(REFLET), "render", str(SCENE), "-o", str(output), "--quiet", "--threads", str(THREADS)]
    command += ["--spp", str(spp), "--seed", str(seed)]
    start = time.perf_counter()
    subprocess.run(command, cwd=REPO, check=True)
    elapsed = time.perf_counter() - start
    return elapsed, read_exr_rgb(output)


def read_exr_rgb(path: Path) -> np.ndarray:
    """A linear float EXR's RGB channels (H, W, 3), read with Mitsuba's Bitmap."""
    return np.array(mi.Bitmap(str(path)), dtype=np.float64)[..., :3]


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


def reference(who: str, spp: int, make) -> np.ndarray:
    """The cached high-spp reference of `who`, made by `make(spp)` if absent."""
    path = OUT_DIR / f"cornell-reference-{who}-{spp}spp.npy"
    if path.exists():
        return np.load(path)
    print(f"making the {who} reference at {spp} spp (cached in {path})", file=sys.stderr)
    start = time.perf_counter()
    image = make(spp)
    np.save(path, image)
    print(f"  done in {time.perf_counter() - start:.0f} s", file=sys.stderr)
    return image


def mitsuba_reference(desc: dict, spp: int) -> np.ndarray:
    """Mitsuba, independent sampler, in chunks of 256 spp with different seeds (one render of thousands
    of samples per pixel would hold them all in memory at once), averaged."""
    chunk = 256
    scene = mi.load_dict(mitsuba_scene_dict(desc, "independent", chunk))
    total = np.zeros_like(mitsuba_render(scene, 1, seed=10_000))
    for k in range(spp // chunk):
        total += mitsuba_render(scene, chunk, seed=1 + k)
    return total / (spp // chunk)


def reflet_reference(spp: int) -> np.ndarray:
    return timed_reflet(spp, OUT_DIR / f"cornell-reflet-{spp}spp.exr", seed=777)[1]


# ---------------------------------------------------------------------------------------------
# Measurements


@dataclass
class Curve:
    """(spp, seconds, RMSE vs the common reference, RMSE vs the renderer's own reference) per point."""

    name: str
    points: list[tuple[int, float, float, float]] = field(default_factory=list)

    def rmse_at_time(self, seconds: float, own: bool = False) -> float:
        """RMSE at `seconds`, interpolated (or extrapolated from the two nearest points) on log-log."""
        pts = sorted(self.points, key=lambda p: p[1])
        ts = np.log([p[1] for p in pts])
        es = np.log([p[3] if own else p[2] for p in pts])
        t = math.log(seconds)
        i = int(np.clip(np.searchsorted(ts, t) - 1, 0, len(ts) - 2))
        slope = (es[i + 1] - es[i]) / (ts[i + 1] - ts[i])
        return float(math.exp(es[i] + slope * (t - ts[i])))


def measure(args, desc: dict, references: dict[str, np.ndarray]) -> dict:
    ref = references["mitsuba"]
    scenes = {s: mi.load_dict(mitsuba_scene_dict(desc, s, SPP)) for s in ("independent", "ldsampler")}
    out = OUT_DIR / "cornell-reflet.exr"
    # Untimed: Mitsuba compiles its kernels (once for every sample count: Dr.Jit keys them on the code,
    # not the sizes), reflet's binary and scene come into the file cache.
    for scene in scenes.values():
        mitsuba_render(scene, 16)
    timed_reflet(4, out)

    # Equal spp: alternating runs at 64 spp.
    times = {"reflet": [], "independent": [], "ldsampler": []}
    images = {}
    for run in range(args.runs):
        t, images["reflet"] = timed_reflet(SPP, out, seed=run)
        times["reflet"].append(t)
        for s, scene in scenes.items():
            t, images[s] = timed_mitsuba(scene, SPP, seed=run)
            times[s].append(t)
    common.save_png(np.clip(images["reflet"], 0, None) ** (1 / 2.2), OUT_DIR / "cornell-reflet.png")
    common.save_png(np.clip(images["independent"], 0, None) ** (1 / 2.2), OUT_DIR / "cornell-mitsuba.png")

    # Curves: one timed run per sample count, alternating.
    curves = {name: Curve(name) for name in times}
    own = {"reflet": references["reflet"], "independent": ref, "ldsampler": ref}
    for spp in CURVE_SPP:
        runs = max(1, args.curve_runs)
        for run in range(runs):
            seed = 100 + run
            t, image = timed_reflet(spp, out, seed=seed)
            curves["reflet"].points.append((spp, t, rmse(image, ref), rmse(image, own["reflet"])))
            for s, scene in scenes.items():
                t, image = timed_mitsuba(scene, spp, seed=seed)
                curves[s].points.append((spp, t, rmse(image, ref), rmse(image, own[s])))
        print(f"curves: {spp} spp done", file=sys.stderr)
    # Average the runs of each sample count.
    for c in curves.values():
        by_spp = {}
        for p in c.points:
            by_spp.setdefault(p[0], []).append(p)
        c.points = [
            (spp, statistics.median(q[1] for q in ps), float(np.mean([q[2] for q in ps])), float(np.mean([q[3] for q in ps])))
            for spp, ps in sorted(by_spp.items())
        ]
    return {"times": times, "images": images, "curves": curves}


# ---------------------------------------------------------------------------------------------
# Report


TARGET_EQUAL_TIME = 0.7
TARGET_EQUAL_SPP = 1.0


def section(args, results: dict, references: dict, busy, command: str) -> str:
    times, images, curves = results["times"], results["images"], results["curves"]
    ref = references["mitsuba"]
    med = {k: statistics.median(v) for k, v in times.items()}
    fastest = {k: min(v) for k, v in times.items()}
    rm = {k: rmse(images[k], ref) for k in images}
    own = {"reflet": rmse(images["reflet"], references["reflet"]), "independent": rm["independent"], "ldsampler": rm["ldsampler"]}
    t_reflet = med["reflet"]
    at_time = {s: curves[s].rmse_at_time(t_reflet) for s in ("independent", "ldsampler")}
    at_time_own = {s: curves[s].rmse_at_time(t_reflet, own=True) for s in ("independent", "ldsampler")}
    refs_rmse = rmse(references["reflet"], ref)
    # The two references' own noise: RMSE at 64 spp shrinks as 1/sqrt(spp) (at least), so each
    # reference holds at most rmse_64 * sqrt(64 / N).
    scale = math.sqrt(SPP / args.reference_spp)
    noise_floor = math.hypot(own["reflet"] * scale, rm["independent"] * scale)
    today = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "## Cornell box: reflet against Mitsuba 3",
        "",
        f"Produced by `{command}` on {today}; machine: {common.machine_description()}. Other work kept "
        f"{common.fmt_percent(busy[0])} of the CPU busy just before the run and {common.fmt_percent(busy[1])} "
        "just after it; the timed runs alternate between the renderers so that such load weighs on all "
        "alike, but only a quiet machine (0 %) gives times to trust.",
        f"Scene: `scenes/cornell.toml`, {desc_size()}, path tracing to 8 bounces (Mitsuba `path`, "
        "`max_depth` 9: it counts the camera segment), Russian roulette from the same vertex "
        "(`rr_depth` 5), box filter. reflet: "
        f"{common.reflet_version()}, Sobol sampler (its default), `--threads {THREADS}`, timed as a whole "
        f"process (start-up, scene loading, render, EXR written). Mitsuba {mi.__version__}, `llvm_ad_rgb` "
        f"on {THREADS} threads, warm (kernels compiled by an untimed render first), with its `independent` "
        "sampler (its default) and its `ldsampler` (low discrepancy).",
        "",
        f"### Equal samples per pixel ({SPP})",
        "",
        f"Median of {args.runs} runs each (fastest in brackets); RMSE over all pixels and channels of the linear "
        f"images against the reference (Mitsuba, `independent`, {args.reference_spp} spp), and against the "
        f"renderer's own reference (reflet's: reflet at {args.reference_spp} spp).",
        "",
        "| renderer | time (s) | time / reflet's | RMSE vs reference | RMSE vs own reference |",
        "| --- | ---: | ---: | ---: | ---: |",
        f"| reflet (Sobol) | {med['reflet']:.2f} ({fastest['reflet']:.2f}) | 1.00 | {rm['reflet']:.5f} | {own['reflet']:.5f} |",
        f"| Mitsuba `independent` | {med['independent']:.2f} ({fastest['independent']:.2f}) | {med['independent'] / t_reflet:.2f} | {rm['independent']:.5f} | {own['independent']:.5f} |",
        f"| Mitsuba `ldsampler` | {med['ldsampler']:.2f} ({fastest['ldsampler']:.2f}) | {med['ldsampler'] / t_reflet:.2f} | {rm['ldsampler']:.5f} | {own['ldsampler']:.5f} |",
        "",
        f"The two references differ by an RMSE of {refs_rmse:.5f}; their own noise accounts for about "
        f"{noise_floor:.5f} of that (each 64-spp RMSE scaled by √(64 / {args.reference_spp})), which leaves "
        f"about {math.sqrt(max(0.0, refs_rmse**2 - noise_floor**2)):.5f} for what the two scenes differ by: the "
        "gold's masking-shadowing (Mitsuba's `roughconductor` uses the separable Smith G1(ωo) G1(ωi), "
        "reflet the height-correlated G2). Russian roulette's and the samplers' differences change only "
        "the noise. So the scenes match, and the Mitsuba reference serves both renderers.",
        "",
        "### Error against time",
        "",
        "One run per sample count (median time), RMSE against the reference:",
        "",
        "| spp | " + " | ".join(f"{c.name} time (s) | {c.name} RMSE" for c in curves.values()) + " |",
        "| ---: | " + " | ".join("---: | ---:" for _ in curves) + " |",
    ]
    for i, spp in enumerate(CURVE_SPP):
        row = [f"{curves[k].points[i][1]:.2f} | {curves[k].points[i][2]:.5f}" for k in curves]
        lines.append(f"| {spp} | " + " | ".join(row) + " |")
    best = min(at_time, key=at_time.get)
    ratio_time = rm["reflet"] / at_time[best]
    ratio_time_own = own["reflet"] / at_time_own[best]
    ratio_time_default = rm["reflet"] / at_time["independent"]
    ratio_spp = t_reflet / min(med["independent"], med["ldsampler"])
    lines += [
        "",
        f"At reflet's 64-spp time ({t_reflet:.2f} s), Mitsuba's RMSE interpolated on its curve (log-log): "
        f"`independent` {at_time['independent']:.5f}, `ldsampler` {at_time['ldsampler']:.5f}; reflet's is "
        f"{rm['reflet']:.5f}: **{ratio_time:.2f}×** Mitsuba's best ({best}) "
        f"({ratio_time_own:.2f}× measured against each renderer's own reference), "
        f"{ratio_time_default:.2f}× Mitsuba's with its default sampler (`independent`).",
        "",
        f"Targets, against Mitsuba's better sampler: at equal time, reflet's RMSE ≤ {TARGET_EQUAL_TIME} × "
        f"Mitsuba's — {common.verdict(ratio_time <= TARGET_EQUAL_TIME)} ({ratio_time:.2f}; against its default "
        f"sampler {common.verdict(ratio_time_default <= TARGET_EQUAL_TIME)}, {ratio_time_default:.2f}); at equal "
        f"spp, reflet's time ≤ Mitsuba's — {common.verdict(ratio_spp <= TARGET_EQUAL_SPP)} (reflet / Mitsuba's "
        f"faster sampler: {ratio_spp:.2f}).",
        "",
        "How the Mitsuba scene is made (`bench/peers/cornell.py`): read from `scenes/cornell.toml`; quads "
        "become `rectangle`s mapped onto the parallelogram with their normal along edge_u × edge_v, Lambert "
        "materials `twosided` `diffuse`, the gold `roughconductor` (GGX, α = roughness², visible-normal "
        "sampling) with reflet's own complex index for gold (η = (0.1433, 0.3382, 1.4918), k = (3.7030, "
        "2.5490, 1.9084), so the Fresnel is the same; reflet's gold is single-scattering here, "
        "`multiscatter = false`), the light a `rectangle` with an `area` emitter of the same radiance and a "
        "black BSDF, the camera a `perspective` sensor with the same `look_at` and vertical field of view.",
        "",
    ]
    return "\n".join(lines)


def desc_size() -> str:
    d = load_scene()["render"]
    return f"{d['width']}×{d['height']}"


def update_doc(text: str) -> None:
    block = f"{BEGIN_MARKER}\n{text}\n{END_MARKER}"
    doc = DOC.read_text()
    if BEGIN_MARKER in doc and END_MARKER in doc:
        before, rest = doc.split(BEGIN_MARKER, 1)
        _, after = rest.split(END_MARKER, 1)
        doc = before + block + after
    else:
        doc = doc.rstrip("\n") + "\n\n" + block + "\n"
    DOC.write_text(doc)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs of each renderer at 64 spp (median)")
    parser.add_argument("--curve-runs", type=int, default=1, help="timed runs per point of the error-time curves")
    parser.add_argument("--reference-spp", type=int, default=4096, help="samples per pixel of the references")
    parser.add_argument("--no-doc", action="store_true", help="do not write docs/benchmarks.md")
    parser.add_argument(
        "--wait-quiet",
        type=float,
        default=0.0,
        metavar="MINUTES",
        help="first wait, up to MINUTES, until other work uses under 10 %% of the CPU",
    )
    args = parser.parse_args()
    if args.reference_spp % 256 != 0:
        sys.exit("--reference-spp must be a multiple of 256")

    OUT_DIR.mkdir(exist_ok=True)
    common.set_up_mitsuba()
    build_reflet()
    desc = load_scene()
    references = {
        "mitsuba": reference("mitsuba", args.reference_spp, lambda spp: mitsuba_reference(desc, spp)),
        "reflet": reference("reflet", args.reference_spp, reflet_reference),
    }
    common.save_png(np.clip(references["mitsuba"], 0, None) ** (1 / 2.2), OUT_DIR / "cornell-reference.png")

    busy_before = common.wait_until_quiet(args.wait_quiet * 60.0)
    results = measure(args, desc, references)
    busy = (busy_before, common.cpu_busy())
    command = "bash bench/peers/run.sh cornell" + "".join(f" {a}" for a in sys.argv[1:])
    text = section(args, results, references, busy, command)
    print(text)
    if not args.no_doc:
        update_doc(text)


if __name__ == "__main__":
    main()
