"""Peer benchmark: Mitsuba 3's own scenes rendered by reflet (reading their XML) and by Mitsuba 3.

For each scene of Mitsuba's public data repository (mitsuba-data: its documentation scenes, the Cornell
box, `hello.xml`), at the scene's own resolution and an equal sample count:

- reflet: `target/release/reflet render SCENE.xml -o OUT.exr --spp N --threads 2 --quiet --lenient
  --allow-outside` as a whole process (reading the XML, meshes and images included); what it mapped
  approximately or dropped comes from its warnings (`reflet check`);
- Mitsuba 3 (`llvm_ad_rgb`): `mi.load_file` then `mi.render(scene, spp=N, seed=0)`, then again with seed 1;
  the second render's time is reported (warm: its kernels compiled);
- RMSE over all pixels and channels of the linear images (each clamped to [0, 10] so that a firefly does
  not decide), beside the noise floor: Mitsuba's seed-0 image against its seed-1 image. A ratio near 1
  means reflet's image differs from Mitsuba's by noise alone; well above 1, by a model difference (the
  "mapped" column says which).

Scenes reflet refuses without `--lenient` are listed with the first refusal.

The data: a checkout of mitsuba-data given by --data (or MITSUBA_DATA); the script never copies it into
the repository. Results go between `<!-- mitsuba-scenes:begin -->` and `<!-- mitsuba-scenes:end -->` in
docs/benchmarks.md, images under bench/peers/out/mitsuba-scenes/.

    bash bench/peers/run.sh mitsuba-scenes --data /path/to/mitsuba-data [--spp 32] [--only NAME] [--no-doc]
"""

from __future__ import annotations

import argparse
import datetime
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import drjit as dr  # noqa: F401 - Dr.Jit's LLVM backend for Mitsuba
import mitsuba as mi
import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
OUT = HERE / "out" / "mitsuba-scenes"
DOC = REPO / "docs" / "benchmarks.md"
REFLET = REPO / "target" / "release" / "reflet"
BEGIN, END = "<!-- mitsuba-scenes:begin -->", "<!-- mitsuba-scenes:end -->"
THREADS = 2

# Scenes of mitsuba-data, relative to its root: every feature reflet maps, and a few it refuses.
SCENES = [
    "scenes/cbox/cbox-rgb.xml",
    "scenes/cbox/cbox.xml",
    "scenes/hello.xml",
    "docs/scenes/variants_cbox_rgb.xml",
    "docs/scenes/bsdf_twosided_cbox.xml",
    "docs/scenes/bsdf_twosided_cbox_onesided.xml",
    "docs/scenes/bsdf_diffuse_plain.xml",
    "docs/scenes/bsdf_diffuse_textured.xml",
    "docs/scenes/bsdf_conductor_gold.xml",
    "docs/scenes/bsdf_conductor_aluminium.xml",
    "docs/scenes/bsdf_roughconductor_copper.xml",
    "docs/scenes/bsdf_roughconductor_anisotropic_aluminium.xml",
    "docs/scenes/bsdf_dielectric_glass.xml",
    "docs/scenes/bsdf_dielectric_diamond.xml",
    "docs/scenes/bsdf_plastic_default.xml",
    "docs/scenes/bsdf_roughplastic_ggx.xml",
    "docs/scenes/bsdf_roughplastic_beckmann.xml",
    "docs/scenes/bsdf_normalmap_with.xml",
    "docs/scenes/bsdf_roughdielectric_glass.xml",
    "docs/scenes/bsdf_thindielectric_glass.xml",
    "docs/scenes/bsdf_blendbsdf.xml",
    "docs/scenes/integrator_direct_both.xml",
    "docs/scenes/integrator_depth_2.xml",
    "docs/scenes/integrator_depth_inf.xml",
    "docs/scenes/emitter_spot_no_texture.xml",
    "docs/scenes/sensor_perspective.xml",
    "docs/scenes/sensor_thinlens.xml",
    "docs/scenes/shape_ply_bunny.xml",
    "docs/scenes/shape_ply_bunny_facet.xml",
    "docs/scenes/shape_rectangle.xml",
    "docs/scenes/shape_disk.xml",
    "docs/scenes/shape_sphere_basic.xml",
    "docs/scenes/shape_cylinder_onesided.xml",
    "docs/scenes/texture_checkerboard.xml",
]


def set_up_mitsuba() -> None:
    mi.set_variant("llvm_ad_rgb")
    mi.set_log_level(mi.LogLevel.Error)


def read_exr(path: Path) -> np.ndarray:
    return np.array(mi.TensorXf(mi.Bitmap(str(path)).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, False)), dtype=np.float64)[..., :3]


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.clip(a, 0.0, 10.0), np.clip(b, 0.0, 10.0)
    return float(np.sqrt(np.mean((a - b) ** 2)))


def reflet_warnings(scene: Path) -> tuple[bool, list[str]]:
    """Whether reflet reads the scene without --lenient, and its warnings (or the refusal)."""
    strict = subprocess.run([str(REFLET), "check", "--allow-outside", str(scene)], capture_output=True, text=True)
    if strict.returncode != 0:
        return False, [strict.stderr.strip().removeprefix("error: ")]
    lines = [l.removeprefix("warning: ") for l in strict.stderr.splitlines() if l.startswith("warning: ")]
    return True, lines


def summary(warnings: list[str]) -> str:
    """The warnings without their file positions, one phrase each, deduplicated."""
    seen = []
    for w in warnings:
        phrase = re.sub(r"^\S+:\d+:\d+: ", "", w).split(":")[0].split(";")[0]
        if phrase not in seen:
            seen.append(phrase)
    return "; ".join(seen) if seen else "exact"


def render_reflet(scene: Path, spp: int, out: Path) -> tuple[float, np.ndarray | None, str]:
    command = [str(REFLET), "render", str(scene), "-o", str(out), "--spp", str(spp), "--threads", str(THREADS),
               "--quiet", "--lenient", "--allow-outside"]
    start = time.perf_counter()
    run = subprocess.run(command, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if run.returncode != 0:
        return elapsed, None, run.stderr.strip()
    return elapsed, read_exr(out), ""


def render_mitsuba(scene: Path, spp: int) -> tuple[float, np.ndarray, np.ndarray]:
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
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()
    if not args.data:
        sys.exit("give --data DIR, a checkout of mitsuba-data (or set MITSUBA_DATA)")
    data = Path(args.data).resolve()
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "reflet-cli"], cwd=REPO, check=True)
    set_up_mitsuba()
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for rel in SCENES:
        if args.only and args.only not in rel:
            continue
        scene = data / rel
        name = Path(rel).stem
        if not scene.exists():
            rows.append(f"| `{rel}` | missing from the data | | | | |")
            continue
        strict, warnings = reflet_warnings(scene)
        r_time, r_image, r_error = render_reflet(scene, args.spp, OUT / f"{name}.reflet.exr")
        try:
            m_time, m0, m1 = render_mitsuba(scene, args.spp)
        except Exception as error:  # noqa: BLE001 - report whatever Mitsuba refuses
            rows.append(f"| `{rel}` | {summary(warnings)} | Mitsuba fails: {str(error).splitlines()[0][:80]} | | | |")
            continue
        floor = rmse(m0, m1)
        if r_image is None or r_image.shape != m0.shape:
            why = r_error.splitlines()[0][:120] if r_error else f"size {None if r_image is None else r_image.shape}"
            rows.append(f"| `{rel}` | refused: {why} | | {floor:.4f} | | {m_time:.2f} s |")
            continue
        error = rmse(r_image, m0)
        save_png(r_image, OUT / f"{name}.reflet.png")
        save_png(m0, OUT / f"{name}.mitsuba.png")
        mapped = ("" if strict else "(lenient) ") + summary(warnings if strict else reflet_warnings_lenient(scene))
        rows.append(f"| `{rel}` | {mapped} | {error:.4f} | {floor:.4f} | {error / floor if floor else float('inf'):.2f} | {r_time:.2f} s / {m_time:.2f} s |")
        print(rows[-1], flush=True)
    section = "\n".join([
        BEGIN,
        f"Mitsuba 3's own scenes (mitsuba-data), {args.spp} spp each, both renderers at the scene's resolution, "
        f"2 threads, {datetime.date.today()} (`bash bench/peers/run.sh mitsuba-scenes --data DIR --spp {args.spp}`). "
        "RMSE over all pixels and channels (values clamped to [0, 10]); the noise floor is Mitsuba against itself "
        "with another seed; ratio = RMSE / floor. reflet's time is the whole process (reading the XML, meshes and "
        "images), Mitsuba's a warm `mi.render` (llvm_ad_rgb). The machine is shared with other jobs: times are "
        "indicative.",
        "",
        "| scene | mapped / dropped (reflet's warnings) | RMSE | noise floor | ratio | time reflet / Mitsuba |",
        "| --- | --- | ---: | ---: | ---: | ---: |",
        *rows,
        END,
    ])
    print(section)
    if not args.no_doc:
        text = DOC.read_text()
        if BEGIN in text:
            text = text[: text.index(BEGIN)] + section + text[text.index(END) + len(END):]
        else:
            text += "\n## Mitsuba 3's scenes read by reflet\n\n" + section + "\n"
        DOC.write_text(text)


def reflet_warnings_lenient(scene: Path) -> list[str]:
    run = subprocess.run([str(REFLET), "check", "--allow-outside", "--lenient", str(scene)], capture_output=True, text=True)
    return [l.removeprefix("warning: ") for l in run.stderr.splitlines() if l.startswith("warning: ")]


if __name__ == "__main__":
    main()
