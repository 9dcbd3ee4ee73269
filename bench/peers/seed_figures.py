"""Peer benchmark: reflet against Mitsuba 3 on the seed's figures.

What it measures, for Figure 1 (grey Lambert sphere) and Figure 4 with metalness 1 (gold GGX metal
sphere), both on the seed's red Lambert plane under the seed's point light (shared/seed/SCENES.md):

- reflet's time as a whole process: `target/release/reflet render SCENE -o OUT.exr --quiet
  --threads 2`, median of N runs (start-up, scene loading, rendering and writing the EXR included);
- Mitsuba 3's warm render time: the same scene built with `mi.load_dict` (variant `llvm_ad_rgb`,
  `direct` integrator), rendered once to JIT-compile its kernels, then N timed renders (each
  `mi.render` plus the conversion of the image to numpy, so the kernel really ran), median;
- the agreement of the two linear images: RMSE over all pixels and channels, and over the pixels
  wholly covered by the sphere; beside it the noise floor (Mitsuba against itself with another seed)
  and the centre pixel of each image against its closed form.

It writes its results between the markers `<!-- seed-figures:begin -->` and
`<!-- seed-figures:end -->` in docs/benchmarks.md, and both renderers' images as PNG (linear values
clamped to [0, 1], as the seed's figures were written) under bench/peers/out/.

Run it from anywhere with

    bash bench/peers/run.sh seed [--runs N] [--wait-quiet MINUTES] [--mitsuba-only] [--no-doc]

run.sh sets up the virtual environment (setup.sh) and the environment Dr.Jit needs.
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import re
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import drjit as dr
import mitsuba as mi
import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
OUT_DIR = HERE / "out"
DOC = REPO / "docs" / "benchmarks.md"
REFLET = REPO / "target" / "release" / "reflet"
BEGIN_MARKER = "<!-- seed-figures:begin -->"
END_MARKER = "<!-- seed-figures:end -->"

# The common scene (shared/seed/SCENES.md).
WIDTH, HEIGHT = 600, 400
SPP = 32
FOV_Y_DEG = 60.0
SPHERE_CENTER = (0.0, 0.0, 3.0)
SPHERE_RADIUS = 1.0
PLANE_Y = -2.0
LIGHT_POSITION = (0.0, 0.0, -2.0)
LIGHT_INTENSITY = 60.0  # W/sr
BACKGROUND = 0.5
THREADS = 2

# Figure 4's gold: Schlick F0, and GGX alpha = sigma^2.
GOLD_F0 = (1.0, 0.85, 0.57)
SIGMA = 0.3

# The "infinite" plane, as rectangles: a near tile of this half-size around the camera, and far tiles
# out to PLANE_FAR around it. One huge rectangle would do in exact arithmetic, but Mitsuba's float32
# hit points on a rectangle scaled to 1e6 are off enough to move the plane's pixels by up to 0.008
# (0.09 at 1e7); at 1e4 they agree with the closed form to 3e-4. The far tiles are reached only by
# rays that travel over 1e4, where the plane's radiance is below 1e-10, so their imprecision is
# harmless; they are there so that rays just below the horizon hit the plane (~0) instead of
# escaping to the background (0.5), as with a truly infinite plane.
PLANE_NEAR = 1e4
PLANE_FAR = 1e8
FAR_CLIP = 1e9


@dataclass(frozen=True)
class Figure:
    """One seed figure: its reflet scene file, its Mitsuba sphere BSDF, the closed form of its
    centre pixel (sphere point (0, 0, 2), lit and seen head-on from distance 4)."""

    name: str
    slug: str
    scene: str
    sphere_bsdf: dict
    centre_closed_form: tuple[float, float, float]


def lambert_centre() -> tuple[float, float, float]:
    """L = (0.5 / pi) * I / d^2 with d = 4."""
    value = 0.5 / math.pi * LIGHT_INTENSITY / 16.0
    return (value, value, value)


def gold_centre() -> tuple[float, float, float]:
    """Head-on, h = n: D = 1 / (pi alpha^2), F = F0, G = 1, f = D F0 / 4, L = f * I / d^2."""
    alpha = SIGMA**2
    d_normal = 1.0 / (math.pi * alpha**2)
    return tuple(d_normal * f0 / 4.0 * LIGHT_INTENSITY / 16.0 for f0 in GOLD_F0)


FIGURES = [
    Figure(
        name="1 — Lambert",
        slug="fig1-lambert",
        scene="scenes/seed/fig1-lambert.toml",
        sphere_bsdf={"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5, 0.5, 0.5]}},
        centre_closed_form=lambert_centre(),
    ),
    Figure(
        name="4 — Cook-Torrance, metalness 1",
        slug="fig4c-cook-torrance-metal1",
        scene="scenes/seed/fig4c-cook-torrance-metal1.toml",
        # Mitsuba's principled BSDF with metallic = 1 keeps only its main specular lobe: GGX with
        # alpha = roughness^2 and Schlick's Fresnel with F0 = base_color (principledhelpers.h,
        # principled_fresnel); `specular` then plays no part. Its G is the separable Smith G1 G1.
        sphere_bsdf={
            "type": "principled",
            "base_color": {"type": "rgb", "value": list(GOLD_F0)},
            "metallic": 1.0,
            "roughness": SIGMA,
        },
        centre_closed_form=gold_centre(),
    ),
]


# ---------------------------------------------------------------------------------------------
# Mitsuba


def set_up_mitsuba() -> None:
    """Mitsuba's LLVM variant on THREADS threads (Dr.Jit finds libLLVM via DRJIT_LIBLLVM_PATH)."""
    try:
        mi.set_variant("llvm_ad_rgb")
    except Exception as error:  # noqa: BLE001 - report any failure to load the LLVM backend
        sys.exit(f"cannot use Mitsuba's llvm_ad_rgb variant ({error}); run through run.sh")
    dr.set_thread_count(THREADS)


def mitsuba_scene_dict(sphere_bsdf: dict) -> dict:
    """The seed's scene for mi.load_dict, without any environment emitter: rays that escape leave
    alpha = 0 in the RGBA film, and the background is composited afterwards (it lights nothing)."""
    T = mi.ScalarTransform4f
    return {
        "type": "scene",
        "integrator": {
            "type": "direct",
            # One shadow ray per light, as the seed does. A BSDF sample can never reach a point
            # light, so BSDF samples would only cost time without changing the image.
            "emitter_samples": 1,
            "bsdf_samples": 0,
        },
        "sensor": {
            "type": "perspective",
            "fov": FOV_Y_DEG,
            "fov_axis": "y",
            "near_clip": 1e-3,
            "far_clip": FAR_CLIP,
            "to_world": T().look_at(origin=[0, 0, 0], target=[0, 0, 1], up=[0, 1, 0]),
            "sampler": {"type": "independent", "sample_count": SPP},
            "film": {
                "type": "hdrfilm",
                "width": WIDTH,
                "height": HEIGHT,
                "pixel_format": "rgba",
                "component_format": "float32",
                "rfilter": {"type": "box"},
            },
        },
        "sphere": {
            "type": "sphere",
            "center": list(SPHERE_CENTER),
            "radius": SPHERE_RADIUS,
            "bsdf": sphere_bsdf,
        },
        "light": {
            "type": "point",
            "position": list(LIGHT_POSITION),
            "intensity": {"type": "rgb", "value": [LIGHT_INTENSITY] * 3},
        },
        **plane_tiles(),
    }


def plane_rectangle(x0: float, x1: float, z0: float, z1: float) -> dict:
    """A red Lambert `rectangle` in the plane y = PLANE_Y covering [x0, x1] x [z0, z1], facing +y.

    `rectangle` spans [-1, 1]^2 in z = 0 with normal +z; rotating by -90 deg about x turns that
    normal into +y, towards the camera and the light."""
    T = mi.ScalarTransform4f
    to_world = (
        T()
        .translate([(x0 + x1) / 2, PLANE_Y, (z0 + z1) / 2])
        .rotate(axis=[1, 0, 0], angle=-90)
        .scale([(x1 - x0) / 2, (z1 - z0) / 2, 1])
    )
    red = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [1.0, 0.0, 0.0]}}
    return {"type": "rectangle", "to_world": to_world, "bsdf": red}


def plane_tiles() -> dict:
    """The infinite plane: the near tile, and the far tiles in front of it and to either side (the
    camera looks down +z; nothing behind it is seen, nor lies between a surface and the light)."""
    n, f = PLANE_NEAR, PLANE_FAR
    return {
        "plane-near": plane_rectangle(-n, n, -n, n),
        "plane-far-front": plane_rectangle(-f, f, n, f),
        "plane-far-left": plane_rectangle(-f, -n, -n, n),
        "plane-far-right": plane_rectangle(n, f, -n, n),
    }


def composite_background(rgba: np.ndarray) -> np.ndarray:
    """rgb + (1 - alpha) * background: each sample that escaped counts as the background colour."""
    rgb, alpha = rgba[..., :3], rgba[..., 3:4]
    return rgb + (1.0 - alpha) * BACKGROUND


def mitsuba_render(scene, spp: int = SPP, seed: int = 0) -> np.ndarray:
    """Render and return the composited linear RGB image (H, W, 3) as float64."""
    rgba = np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)
    return composite_background(rgba)


def timed_mitsuba_render(scene) -> tuple[float, np.ndarray]:
    """One warm render, timed: `mi.render` and the conversion to numpy (so the kernel really ran)."""
    start = time.perf_counter()
    image = mitsuba_render(scene)
    return time.perf_counter() - start, image


# ---------------------------------------------------------------------------------------------
# reflet


def build_reflet() -> None:
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=REPO, check=True)


def reflet_command(scene: str, output: Path) -> list[str]:
    return [str(REFLET), "render", scene, "-o", str(output), "--quiet", "--threads", str(THREADS)]


def timed_reflet_run(scene: str, output: Path) -> float:
    """One run of the command line, timed as a whole process."""
    start = time.perf_counter()
    subprocess.run(reflet_command(scene, output), cwd=REPO, check=True)
    return time.perf_counter() - start


def read_exr_rgb(path: Path) -> np.ndarray:
    """Read a linear float EXR with Mitsuba's Bitmap; return its RGB channels (H, W, 3)."""
    image = np.array(mi.Bitmap(str(path)), dtype=np.float64)
    if image.shape[:2] != (HEIGHT, WIDTH) or image.shape[2] < 3:
        sys.exit(f"{path}: expected a {WIDTH}x{HEIGHT} RGB image, got shape {image.shape}")
    return image[..., :3]


# ---------------------------------------------------------------------------------------------
# Comparison


def sphere_coverage() -> np.ndarray:
    """For each pixel, how many of its four corners see the sphere (0 to 4), shape (H, W).

    The camera looks down +z with a vertical field of view FOV_Y_DEG. Everything here is symmetric
    in x, so it does not depend on which way a renderer orders its columns."""
    tan_half = math.tan(math.radians(FOV_Y_DEG) / 2.0)
    xs = (2.0 * np.arange(WIDTH + 1) / WIDTH - 1.0) * tan_half * WIDTH / HEIGHT
    ys = (1.0 - 2.0 * np.arange(HEIGHT + 1) / HEIGHT) * tan_half
    dx, dy = np.meshgrid(xs, ys)
    # A ray from the origin along d = (dx, dy, 1) hits the sphere iff its squared distance to the
    # centre, |c|^2 - (c.d)^2 / |d|^2, is at most r^2.
    c = np.array(SPHERE_CENTER)
    d2 = dx**2 + dy**2 + 1.0
    cd = c[0] * dx + c[1] * dy + c[2]
    hits = ((c @ c - cd**2 / d2) <= SPHERE_RADIUS**2).astype(int)
    return hits[:-1, :-1] + hits[1:, :-1] + hits[:-1, 1:] + hits[1:, 1:]


def sphere_mask() -> np.ndarray:
    """The pixels wholly covered by the sphere (the rays through all four corners hit it)."""
    return sphere_coverage() == 4


def region_masks() -> dict[str, np.ndarray]:
    """Disjoint pixel regions, to tell where two images disagree: the sphere's interior, its
    silhouette (pixels it partly covers), the row just below the horizon, the plane and the
    background."""
    coverage = sphere_coverage()
    rows = np.broadcast_to(np.arange(HEIGHT)[:, None], (HEIGHT, WIDTH))
    free = coverage == 0
    return {
        "sphere interior": coverage == 4,
        "sphere silhouette": (coverage > 0) & (coverage < 4),
        "horizon row": free & (rows == HEIGHT // 2),
        "plane": free & (rows > HEIGHT // 2),
        "background": free & (rows < HEIGHT // 2),
    }


def rmse(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None) -> float:
    diff = a - b if mask is None else (a - b)[mask]
    return float(np.sqrt(np.mean(diff**2)))


def region_report(a: np.ndarray, b: np.ndarray) -> str:
    """RMSE and mean difference (a - b) per region, one line each."""
    lines = []
    for name, mask in region_masks().items():
        diff = (a - b)[mask]
        lines.append(
            f"  {name:18s} {int(mask.sum()):6d} px  RMSE {np.sqrt(np.mean(diff**2)):.5f}"
            f"  mean diff {diff.mean(axis=0)}"
        )
    return "\n".join(lines)


def centre_pixel(image: np.ndarray) -> np.ndarray:
    """The mean of the 2x2 pixels around the image centre (which falls on a pixel corner)."""
    h, w = HEIGHT // 2, WIDTH // 2
    return image[h - 1 : h + 1, w - 1 : w + 1].reshape(-1, 3).mean(axis=0)


def check_orientation(image: np.ndarray, who: str) -> None:
    """The top row must be background and the bottom row red plane: catches a vertical flip."""
    top, bottom = image[0].mean(axis=0), image[-1].mean(axis=0)
    if not (np.allclose(top, BACKGROUND, atol=0.02) and bottom[0] > 0.1 and bottom[1] < 0.02):
        sys.exit(f"{who}: image looks flipped or wrong: top row {top}, bottom row {bottom}")


def save_png(image: np.ndarray, path: Path) -> None:
    """Linear values clamped to [0, 1], times 255, as the seed's figures were written."""
    pixels = np.clip(image, 0.0, 1.0) * 255.0 + 0.5
    bitmap = mi.Bitmap(pixels.astype(np.uint8), mi.Bitmap.PixelFormat.RGB)
    bitmap.write(str(path))


# ---------------------------------------------------------------------------------------------
# Report


@dataclass
class Result:
    figure: Figure
    mitsuba_time: float
    mitsuba_fastest: float
    mitsuba_centre: np.ndarray
    noise_floor_all: float
    noise_floor_sphere: float
    reflet_time: float | None = None
    reflet_fastest: float | None = None
    reflet_centre: np.ndarray | None = None
    rmse_all: float | None = None
    rmse_sphere: float | None = None


def fmt(value: float | None, digits: int) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def fmt_percent(fraction: float | None) -> str:
    return "an unknown share" if fraction is None else f"{100 * fraction:.0f} %"


def fmt_rgb(rgb: np.ndarray | None) -> str:
    return "—" if rgb is None else "(" + ", ".join(f"{c:.4f}" for c in rgb) + ")"


def machine_description() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        text = Path("/proc/cpuinfo").read_text()
        match = re.search(r"^model name\s*:\s*(.+)$", text, re.MULTILINE)
        if match:
            cpu = match.group(1).strip()
    except OSError:
        pass
    return f"{cpu}, `nproc` = {os.cpu_count()}"


def git(*args: str) -> str:
    try:
        run = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True)
    except OSError:
        return ""
    return run.stdout.strip() if run.returncode == 0 else ""


def reflet_version() -> str:
    """The commit reflet was built from, and whether its sources had changes not yet committed."""
    commit = git("rev-parse", "--short", "HEAD")
    dirty = git("status", "--porcelain", "--", "crates", "Cargo.toml", "Cargo.lock")
    if not commit:
        return "a work tree with no commit yet"
    return f"commit {commit}" + (" with uncommitted changes" if dirty else "")


def cpu_busy(seconds: float = 2.0) -> float | None:
    """The fraction of the machine's CPU time that was busy over the next `seconds` (from
    /proc/stat): measured while this script does nothing, it is the load of other work."""

    def busy_and_total() -> tuple[int, int]:
        fields = [int(x) for x in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
        idle = fields[3] + fields[4]  # idle + iowait
        return sum(fields) - idle, sum(fields)

    try:
        busy0, total0 = busy_and_total()
        time.sleep(seconds)
        busy1, total1 = busy_and_total()
    except (OSError, ValueError, IndexError):
        return None
    return (busy1 - busy0) / max(1, total1 - total0)


def markdown_section(
    results: list[Result], runs: int, command: str, mi_version: str, busy: tuple[float | None, ...]
) -> str:
    today = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "## Seed figures: reflet against Mitsuba 3",
        "",
        f"Produced by `{command}` on {today}; machine: {machine_description()}. Other work "
        f"kept {fmt_percent(busy[0])} of the CPU busy just before the run and "
        f"{fmt_percent(busy[1])} just after it; the timed runs alternate between the two "
        "renderers so that such load weighs on both alike, but only a quiet machine (0 %) "
        "gives times to trust.",
        f"reflet: {reflet_version()}, `--threads {THREADS}`, timed as a whole process "
        f"(start-up, scene loading, render, EXR written), median of {runs} runs after one "
        f"untimed run. Mitsuba {mi_version}, variant `llvm_ad_rgb` on {THREADS} threads, warm: "
        f"one untimed render compiles the kernels, then the median of {runs} renders "
        "(`mi.render` and the conversion to numpy).",
        "",
        "| figure | reflet time (s) | Mitsuba warm time (s) | ratio reflet / Mitsuba "
        "| RMSE all | RMSE sphere | noise floor all | noise floor sphere |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in results:
        ratio = None if r.reflet_time is None else r.reflet_time / r.mitsuba_time
        lines.append(
            f"| {r.figure.name} | {fmt(r.reflet_time, 3)} | {fmt(r.mitsuba_time, 3)} "
            f"| {fmt(ratio, 2)} | {fmt(r.rmse_all, 5)} | {fmt(r.rmse_sphere, 5)} "
            f"| {fmt(r.noise_floor_all, 5)} | {fmt(r.noise_floor_sphere, 5)} |"
        )
    fastest = [
        f"Figure {r.figure.name.split()[0]}: reflet {fmt(r.reflet_fastest, 3)} s, Mitsuba "
        f"{r.mitsuba_fastest:.3f} s"
        + ("" if r.reflet_fastest is None else f" (ratio {r.reflet_fastest / r.mitsuba_fastest:.2f})")
        for r in results
    ]
    lines += [
        "",
        f"The fastest of the {runs} runs, less disturbed by other work: " + "; ".join(fastest) + ".",
        "",
        "Centre pixel, linear RGB: the closed form is the value at the exact image centre (the "
        "sphere point (0, 0, 2), seen and lit head-on from distance 4); the renders give the mean "
        "of the 2×2 pixels around it, over which the gold highlight already falls by about 1 %:",
        "",
        "| figure | closed form | reflet | Mitsuba |",
        "| --- | --- | --- | --- |",
    ]
    for r in results:
        lines.append(
            f"| {r.figure.name} | {fmt_rgb(np.array(r.figure.centre_closed_form))} "
            f"| {fmt_rgb(r.reflet_centre)} | {fmt_rgb(r.mitsuba_centre)} |"
        )
    lines += ["", *targets(results), "", METHOD_NOTES.strip(), ""]
    return "\n".join(lines)


# The project lead's expectations for Figure 1.
TARGET_RMSE_FIG1 = 0.005
TARGET_RATIO_FIG1 = 0.5


def verdict(ok: bool) -> str:
    return "met" if ok else "**not met**"


def targets(results: list[Result]) -> list[str]:
    """Figure 1 against the expectations: the images agree, and reflet takes at most half the time."""
    fig1 = results[0]
    if fig1.reflet_time is None:
        return ["Targets: not checked (reflet was not run)."]
    ratio = fig1.reflet_time / fig1.mitsuba_time
    return [
        f"Targets for Figure 1: RMSE ≤ {TARGET_RMSE_FIG1} — {verdict(fig1.rmse_all <= TARGET_RMSE_FIG1)} "
        f"({fig1.rmse_all:.5f}); reflet's whole-process time ≤ {TARGET_RATIO_FIG1} × Mitsuba's warm "
        f"render time — {verdict(ratio <= TARGET_RATIO_FIG1)} (ratio {ratio:.2f})."
    ]


METHOD_NOTES = f"""
How the Mitsuba scene is built (`bench/peers/seed_figures.py`, from shared/seed/SCENES.md, not
from reflet's scene files):

- Camera: `perspective`, `fov` {FOV_Y_DEG:g} on `fov_axis = "y"`, `look_at` from the origin to
  (0, 0, 1), up (0, 1, 0); film {WIDTH}×{HEIGHT}, `box` filter, {SPP} samples per pixel from the
  `independent` sampler (Mitsuba's stratified samplers round 32 up to 35, 36 or 64 samples, which
  would not be the same work; so Mitsuba's pixels are a little noisier than jittered ones).
- Integrator: `direct` with one emitter sample and no BSDF sample (a BSDF sample never reaches a
  point light: it would cost time and change nothing). Light: `point`, intensity {LIGHT_INTENSITY:g}
  W/sr in each channel.
- Plane: Lambert (1, 0, 0) `rectangle`s facing +y: a near tile of half-size 1e{math.log10(PLANE_NEAR):.0f} and
  far tiles out to 1e{math.log10(PLANE_FAR):.0f} (far clip 1e{math.log10(FAR_CLIP):.0f}). One rectangle of half-size 1e6 puts
  Mitsuba's float32 hit points far enough off to move the plane's pixels by up to 0.008; the far
  tiles are hit only beyond 1e4, where the plane is black, and stop rays just below the horizon
  from escaping. Sphere: the `sphere` shape.
- Background: no environment emitter; the film is RGBA and the image is `rgb + (1 − alpha) · 0.5`,
  so escaping rays show 0.5 and light nothing.
- Figure 4, metalness 1: Mitsuba's `principled` BSDF with `metallic` 1, `base_color` (1, 0.85,
  0.57), `roughness` {SIGMA:g}. With metallic 1 its diffuse, sheen and transmission lobes vanish and
  the one lobe left is GGX with α = roughness² = {SIGMA**2:g} and Schlick's Fresnel with F0 =
  base_color: the same D and F as the seed's Cook-Torrance. It differs in G: Mitsuba uses the
  separable Smith G1(ωo) G1(ωi), where reflet uses the height-correlated Smith G2; the two agree at
  normal incidence and differ most at grazing angles, near the sphere's silhouette.
  (`roughconductor` with `material = "none"` scaled by `specular_reflectance` was the other choice;
  its Fresnel is the constant F0, with no Schlick rise at grazing angles, so it is further away.)
- Agreement: RMSE over all pixels and channels of the two linear images, and over the pixels whose
  four corners all see the sphere. The noise floor is the same RMSE between two Mitsuba renders
  with different seeds: what two unbiased {SPP}-spp renders of this scene differ by from noise
  alone (reflet's jittered samples are less noisy than Mitsuba's independent ones, so an RMSE
  between reflet and Mitsuba at or below the floor is all noise).
"""


def update_doc(section: str) -> None:
    """Replace what lies between the markers (or append the marked section); keep the rest."""
    block = f"{BEGIN_MARKER}\n{section}\n{END_MARKER}"
    text = DOC.read_text() if DOC.exists() else "# Benchmarks\n"
    if BEGIN_MARKER in text and END_MARKER in text:
        before, rest = text.split(BEGIN_MARKER, 1)
        _, after = rest.split(END_MARKER, 1)
        text = before + block + after
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    DOC.parent.mkdir(parents=True, exist_ok=True)
    DOC.write_text(text)


# ---------------------------------------------------------------------------------------------


def measure(figure: Figure, runs: int, with_reflet: bool) -> Result:
    """Time both renderers on one figure and compare their images.

    The timed runs alternate, one reflet run then one Mitsuba render, so that any other load on the
    machine weighs on both alike. Before them, one untimed run of each: Mitsuba's compiles its
    kernels, reflet's brings the binary and the scene into the file cache."""
    scene = mi.load_dict(mitsuba_scene_dict(figure.sphere_bsdf))
    mitsuba_image = mitsuba_render(scene)
    reflet_output = OUT_DIR / f"reflet-{figure.slug}.exr"
    if with_reflet:
        timed_reflet_run(figure.scene, reflet_output)

    mitsuba_times, reflet_times = [], []
    for _ in range(runs):
        if with_reflet:
            reflet_times.append(timed_reflet_run(figure.scene, reflet_output))
        elapsed, mitsuba_image = timed_mitsuba_render(scene)
        mitsuba_times.append(elapsed)

    check_orientation(mitsuba_image, f"Mitsuba, figure {figure.name}")
    save_png(mitsuba_image, OUT_DIR / f"mitsuba-{figure.slug}.png")
    other_seed = mitsuba_render(scene, seed=1)
    mask = sphere_mask()
    result = Result(
        figure=figure,
        mitsuba_time=statistics.median(mitsuba_times),
        mitsuba_fastest=min(mitsuba_times),
        mitsuba_centre=centre_pixel(mitsuba_image),
        noise_floor_all=rmse(mitsuba_image, other_seed),
        noise_floor_sphere=rmse(mitsuba_image, other_seed, mask),
    )
    if with_reflet:
        reflet_image = read_exr_rgb(reflet_output)
        check_orientation(reflet_image, f"reflet, {figure.scene}")
        save_png(reflet_image, OUT_DIR / f"reflet-{figure.slug}.png")
        result.reflet_time = statistics.median(reflet_times)
        result.reflet_fastest = min(reflet_times)
        result.reflet_centre = centre_pixel(reflet_image)
        result.rmse_all = rmse(reflet_image, mitsuba_image)
        result.rmse_sphere = rmse(reflet_image, mitsuba_image, mask)
        print(f"figure {figure.name}, reflet - Mitsuba by region:", file=sys.stderr)
        print(region_report(reflet_image, mitsuba_image), file=sys.stderr)
    return result


def wait_until_quiet(timeout: float, threshold: float = 0.10) -> float | None:
    """Wait until other work keeps under `threshold` of the CPU busy, or `timeout` seconds have
    passed; return the last busy fraction measured."""
    deadline = time.monotonic() + timeout
    busy = cpu_busy()
    while busy is not None and busy >= threshold and time.monotonic() < deadline:
        print(f"waiting for a quiet machine: {100 * busy:.0f} % of the CPU busy", file=sys.stderr)
        time.sleep(10.0)
        busy = cpu_busy()
    return busy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=10, help="timed runs of each renderer (median)")
    parser.add_argument("--mitsuba-only", action="store_true", help="skip reflet (no comparison)")
    parser.add_argument("--no-doc", action="store_true", help="do not write docs/benchmarks.md")
    parser.add_argument(
        "--wait-quiet",
        type=float,
        default=0.0,
        metavar="MINUTES",
        help="first wait, up to MINUTES, until other work uses under 10 %% of the CPU",
    )
    args = parser.parse_args()

    OUT_DIR.mkdir(exist_ok=True)
    set_up_mitsuba()
    if not args.mitsuba_only:
        build_reflet()

    busy_before = wait_until_quiet(args.wait_quiet * 60.0)
    results = [measure(figure, args.runs, with_reflet=not args.mitsuba_only) for figure in FIGURES]

    command = "bash bench/peers/run.sh seed" + "".join(f" {a}" for a in sys.argv[1:])
    busy = (busy_before, cpu_busy())
    section = markdown_section(results, args.runs, command, mi.__version__, busy)
    print(section)
    if not args.no_doc:
        update_doc(section)


if __name__ == "__main__":
    main()
