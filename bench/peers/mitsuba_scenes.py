"""Peer benchmark: Mitsuba 3's own scenes rendered by reflet (reading their XML) and by Mitsuba 3.

For every scene of Mitsuba's public data repository (mitsuba-data: its documentation scenes, its example
scenes and the scenes of its render tests), at the scene's own resolution and an equal sample count:

- reflet: `target/release/reflet render SCENE.xml -o OUT.exr --spp N --threads 2 --quiet --lenient
  --allow-outside` as a whole process (reading the XML, meshes and images included); what it mapped
  approximately or dropped comes from its warnings (`reflet check`);
- Mitsuba 3 (`llvm_ad_rgb`): `mi.load_file` then `mi.render(scene, spp=N, seed=0)`, then again with seed 1;
  the second render's time is reported (warm: its kernels compiled);
- RMSE over all pixels and channels of the linear images (each clamped to [0, 10] so that a firefly does
  not decide), beside the noise floor. Each renderer renders twice (seeds 0 and 1), so each one's own noise
  is known: n_r = RMSE(reflet₀, reflet₁) / √2 and n_m = RMSE(Mitsuba₀, Mitsuba₁) / √2 per image. Two
  unbiased renders of the same scene then differ by √(n_r² + n_m²) (the floor); ratio = RMSE(reflet₀,
  Mitsuba₀) / floor. A ratio near 1 means the images differ by noise alone, whichever renderer is the
  noisier (that is the "noise" column, n_r / n_m at equal spp); well above 1, by a model difference (the
  "mapped" column says which).

Scenes reflet refuses without `--lenient` are listed with their first refusal; a few (LENIENT) are also
rendered with `--lenient` to show what the fallback gives.

The data: a checkout of mitsuba-data given by --data (or MITSUBA_DATA); the script never copies it into
the repository. Results go between `<!-- mitsuba-scenes:begin -->` and `<!-- mitsuba-scenes:end -->` in
docs/benchmarks.md, images under bench/peers/out/mitsuba-scenes/.

    bash bench/peers/run.sh mitsuba-scenes --data /path/to/mitsuba-data [--spp 32] [--downscale K] [--only NAME] [--no-doc]
"""

from __future__ import annotations

import argparse
import datetime
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import drjit as dr  # noqa: F401 - Dr.Jit's LLVM backend for Mitsuba
import mitsuba as mi
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchdoc import write_section  # noqa: E402

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
OUT = HERE / "out" / "mitsuba-scenes"
DOC = REPO / "docs" / "benchmarks.md"
REFLET = REPO / "target" / "release" / "reflet"
BEGIN, END = "<!-- mitsuba-scenes:begin -->", "<!-- mitsuba-scenes:end -->"
THREADS = 2
# The documentation scenes' `$spp` (the sample count itself is set by --spp).
DEFINE = ["-D", "spp=4"]

# Where the scenes are in mitsuba-data: its documentation scenes, its example scenes and the scenes of its
# render tests (`include/` and `fragments/` folders hold pieces of scenes, not scenes).
FOLDERS = ["scenes", "docs/scenes", "tests/scenes"]

# Scenes reflet refuses that are still rendered with --lenient, to show what the fallback gives.
LENIENT = [
    "docs/scenes/bsdf_roughdielectric_glass.xml",
    "docs/scenes/bsdf_thindielectric_glass.xml",
    "docs/scenes/bsdf_blendbsdf.xml",
    "docs/scenes/bsdf_bumpmap_with.xml",
    "docs/scenes/sensor_thinlens.xml",
    "docs/scenes/shape_cylinder_onesided.xml",
]


def downscaled(data: Path, factor: int) -> Path:
    """A copy of the data under OUT whose films of 256 pixels or more across are `factor` times smaller
    (both renderers then read the same smaller scenes); the data itself is left as it is."""
    copy = OUT / f"data-{factor}x"
    if not copy.exists():
        shutil.copytree(data, copy, ignore=shutil.ignore_patterns(".git"))
        size = re.compile(r'(<integer\s+name="(?:width|height)"\s+value=")(\d+)(")')
        for xml in copy.rglob("*.xml"):
            text = xml.read_text()
            smaller = size.sub(lambda m: m[1] + (str(max(1, int(m[2]) // factor)) if int(m[2]) >= 256 else m[2]) + m[3], text)
            if smaller != text:
                xml.write_text(smaller)
    return copy


def scenes(data: Path) -> list[str]:
    """Every scene file of the data set, relative to its root, sorted."""
    found = []
    for folder in FOLDERS:
        for path in sorted((data / folder).rglob("*.xml")):
            rel = path.relative_to(data)
            if not {"include", "fragments"} & set(rel.parts):
                found.append(rel.as_posix())
    return found


def set_up_mitsuba() -> None:
    mi.set_variant("llvm_ad_rgb")
    mi.set_log_level(mi.LogLevel.Error)


def read_exr(path: Path) -> np.ndarray:
    return np.array(mi.TensorXf(mi.Bitmap(str(path)).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, False)), dtype=np.float64)[..., :3]


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.clip(a, 0.0, 10.0), np.clip(b, 0.0, 10.0)
    return float(np.sqrt(np.mean((a - b) ** 2)))


def comparison(r0: np.ndarray, r1: np.ndarray | None, m0: np.ndarray, m1: np.ndarray) -> tuple[float, float, float, str]:
    """`(rmse, floor, ratio, noise)` of reflet's render r0 against Mitsuba's m0, each renderer's noise taken
    from its second render with another seed (r1, m1): the floor is √(n_r² + n_m²), what two unbiased
    renders differ by; noise is n_r / n_m."""
    error = rmse(r0, m0)
    noise_m = rmse(m0, m1) / np.sqrt(2)
    noise_r = rmse(r0, r1) / np.sqrt(2) if r1 is not None else float("nan")
    floor = float(np.hypot(noise_r, noise_m))
    ratio = error / floor if floor else float("inf")
    return error, floor, ratio, (f"{noise_r / noise_m:.2f}" if noise_m else "–")


def reflet_warnings(scene: Path) -> tuple[bool, list[str]]:
    """Whether reflet reads the scene without --lenient, and its warnings (or the refusal)."""
    strict = subprocess.run([str(REFLET), "check", "--allow-outside", *DEFINE, str(scene)], capture_output=True, text=True)
    if strict.returncode != 0:
        return False, [strict.stderr.strip().removeprefix("error: ")]
    lines = [l.removeprefix("warning: ") for l in strict.stderr.splitlines() if l.startswith("warning: ")]
    return True, lines


def refusal(error: str) -> str:
    """The first refusal without its file position and its help."""
    return re.sub(r"^\S+:\d+:\d+: ", "", error).split(" (help:")[0][:140]


def summary(warnings: list[str]) -> str:
    """The warnings without their file positions, one phrase each, deduplicated."""
    seen = []
    for w in warnings:
        if w.startswith(f"--define {DEFINE[1]}"):
            continue  # the benchmark's own $spp, unused by this scene
        phrase = re.sub(r"^\S+:\d+:\d+: ", "", w).split(":")[0].split(";")[0]
        if phrase not in seen:
            seen.append(phrase)
    return "; ".join(seen) if seen else "exact"


def render_reflet(scene: Path, spp: int, out: Path, seed: int = 0) -> tuple[float, np.ndarray | None, str]:
    command = [str(REFLET), "render", str(scene), "-o", str(out), "--spp", str(spp), "--threads", str(THREADS),
               "--seed", str(seed), "--quiet", "--lenient", "--allow-outside", *DEFINE]
    start = time.perf_counter()
    run = subprocess.run(command, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if run.returncode != 0:
        return elapsed, None, run.stderr.strip()
    return elapsed, read_exr(out), ""


def render_mitsuba(scene: Path, spp: int) -> tuple[float, np.ndarray, np.ndarray]:
    # Some scenes take their sample count as `$spp` without a <default>; Mitsuba refuses a parameter the
    # scene does not use, so it is given only where needed (reflet merely warns about an unused one).
    try:
        loaded = mi.load_file(str(scene), spp=spp)
    except Exception as error:  # noqa: BLE001 - Mitsuba raises RuntimeError for an unused parameter
        if "unused parameters" not in str(error).lower():
            raise
        loaded = mi.load_file(str(scene))
    first = np.array(mi.render(loaded, spp=spp, seed=0), dtype=np.float64)[..., :3]
    start = time.perf_counter()
    second = np.array(mi.render(loaded, spp=spp, seed=1), dtype=np.float64)[..., :3]
    return time.perf_counter() - start, first, second


def save_png(image: np.ndarray, path: Path) -> None:
    srgb = np.where(image <= 0.0031308, 12.92 * image, 1.055 * np.power(np.clip(image, 0.0031308, None), 1 / 2.4) - 0.055)
    mi.util.write_bitmap(str(path), np.clip(srgb, 0, 1).astype(np.float32), write_async=False)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", default=os.environ.get("MITSUBA_DATA"), help="a checkout of mitsuba-data")
    parser.add_argument("--spp", type=int, default=32)
    parser.add_argument("--only", help="scenes whose path contains this")
    parser.add_argument("--downscale", type=int, default=1, help="divide films of 256 pixels or more by this")
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()
    if not args.data:
        sys.exit("give --data DIR, a checkout of mitsuba-data (or set MITSUBA_DATA)")
    data = Path(args.data).resolve()
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "reflet-cli"], cwd=REPO, check=True)
    set_up_mitsuba()
    OUT.mkdir(parents=True, exist_ok=True)
    if args.downscale > 1:
        data = downscaled(data, args.downscale)
    rows = []
    counts = {"exact or approximated": 0, "lenient": 0, "refused": 0, "Mitsuba fails": 0}
    ratios = []
    for rel in scenes(data):
        if args.only and args.only not in rel:
            continue
        scene = data / rel
        name = rel.removesuffix(".xml").replace("/", "-")
        strict, warnings = reflet_warnings(scene)
        if not strict and rel not in LENIENT:
            counts["refused"] += 1
            rows.append(f"| `{rel}` | refused: {refusal(warnings[0])} | | | | | |")
            print(rows[-1], flush=True)
            continue
        r_time, r_image, r_error = render_reflet(scene, args.spp, OUT / f"{name}.reflet.exr")
        try:
            m_time, m0, m1 = render_mitsuba(scene, args.spp)
        except Exception as error:  # noqa: BLE001 - report whatever Mitsuba refuses
            counts["Mitsuba fails"] += 1
            rows.append(f"| `{rel}` | {summary(warnings)} | Mitsuba fails: {str(error).splitlines()[0][:80]} | | | | |")
            print(rows[-1], flush=True)
            continue
        if r_image is None or r_image.shape != m0.shape:
            why = r_error.splitlines()[0][:120] if r_error else f"size {None if r_image is None else r_image.shape}"
            counts["refused"] += 1
            rows.append(f"| `{rel}` | refused: {why} | | | | | {m_time:.2f} s |")
            print(rows[-1], flush=True)
            continue
        _, r_again, _ = render_reflet(scene, args.spp, OUT / f"{name}.reflet-seed1.exr", seed=1)
        error, floor, ratio, relative_noise = comparison(r_image, r_again, m0, m1)
        save_png(r_image, OUT / f"{name}.reflet.png")
        save_png(m0, OUT / f"{name}.mitsuba.png")
        counts["exact or approximated" if strict else "lenient"] += 1
        if strict:
            ratios.append(ratio)
        mapped = ("" if strict else "(lenient) ") + summary(warnings if strict else reflet_warnings_lenient(scene))
        rows.append(
            f"| `{rel}` | {mapped} | {error:.4f} | {floor:.4f} | {ratio:.2f} | {relative_noise} | {r_time:.2f} s / {m_time:.2f} s |"
        )
        print(rows[-1], flush=True)
    within = sum(r < 1.5 for r in ratios)
    tally = (
        f"{sum(counts.values())} scene files: {counts['exact or approximated']} read by reflet as they are and rendered "
        f"by both ({within} of them within 1.5 × the noise floor, median ratio "
        f"{float(np.median(ratios)) if ratios else float('nan'):.2f}), {counts['lenient']} refused but rendered with "
        f"--lenient to show the fallback, {counts['refused']} refused (the first refusal shown), "
        f"{counts['Mitsuba fails']} that Mitsuba itself does not load."
    )
    section = "\n".join([
        BEGIN,
        f"Mitsuba 3's own scenes (mitsuba-data), {args.spp} spp each, both renderers at the scene's resolution"
        + (f" divided by {args.downscale} where it is 256 pixels or more" if args.downscale > 1 else "")
        + f", 2 threads, {datetime.date.today()} (`bash bench/peers/run.sh mitsuba-scenes --data DIR --spp {args.spp}"
        + (f" --downscale {args.downscale}" if args.downscale > 1 else "")
        + "`). "
        "RMSE of reflet against Mitsuba over all pixels and channels (values clamped to [0, 10]); the floor is what "
        "two unbiased renders would differ by, √(n_r² + n_m²), each renderer's noise n measured against itself with "
        "another seed; ratio = RMSE / floor (≈ 1: noise alone); noise = n_r / n_m, reflet's noise against "
        "Mitsuba's at equal spp. reflet's time is the whole process (reading the XML, meshes and "
        "images), Mitsuba's a warm `mi.render` (llvm_ad_rgb). The machine is shared with other jobs: times are "
        "indicative.",
        "",
        tally,
        "",
        "| scene | mapped / dropped (reflet's warnings) | RMSE | floor | ratio | noise | time reflet / Mitsuba |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
        *rows,
        END,
    ])
    print(section)
    if not args.no_doc:
        write_section(DOC, BEGIN, END, section, "## Mitsuba 3's scenes read by reflet")


def reflet_warnings_lenient(scene: Path) -> list[str]:
    run = subprocess.run([str(REFLET), "check", "--allow-outside", "--lenient", *DEFINE, str(scene)], capture_output=True, text=True)
    return [l.removeprefix("warning: ") for l in run.stderr.splitlines() if l.startswith("warning: ")]


if __name__ == "__main__":
    main()
