"""Peer benchmark: reflet's own scenes written as Mitsuba XML (`reflet convert`) and rendered by Mitsuba 3.

For every scene of the repository's `scenes/` and `scenes/seed/` folders (the seed's figures, the
Cornell box, the bunny scenes, the sky, the checker, the furnace), at the scene's resolution and an
equal sample count:

- `target/release/reflet convert SCENE.toml -o OUT/NAME.xml`; its warnings ("Mitsuba renders this
  differently: ...") are what the "written as" column summarises;
- reflet: `target/release/reflet render SCENE.toml -o OUT/NAME.reflet.exr --spp N --threads 2 --quiet`;
- Mitsuba 3 (`llvm_ad_rgb`): `mi.load_file(NAME.xml)`, rendered with seeds 0 and 1 (the second one timed);
  where the scene has a background colour, Mitsuba's RGBA film is composited over it (Mitsuba's
  background would light the scene, so the writer leaves it to the alpha channel);
- RMSE over all pixels and channels (values clamped to [0, 10]) against the floor that the two
  renderers' own noise gives (each renders with seeds 0 and 1), as in mitsuba_scenes.py.

Results go between `<!-- mitsuba-export:begin -->` and `<!-- mitsuba-export:end -->` in
docs/benchmarks.md; the XML files and images under bench/peers/out/mitsuba-export/.

    bash bench/peers/run.sh mitsuba-export [--spp 64] [--only NAME] [--no-doc]
"""

from __future__ import annotations

import argparse
import datetime
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import mitsuba as mi
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchdoc import write_section  # noqa: E402

from mitsuba_scenes import REFLET, REPO, THREADS, comparison, read_exr, save_png, set_up_mitsuba

OUT = Path(__file__).resolve().parent / "out" / "mitsuba-export"
DOC = REPO / "docs" / "benchmarks.md"
BEGIN, END = "<!-- mitsuba-export:begin -->", "<!-- mitsuba-export:end -->"
PREFIX = "warning: Mitsuba renders this differently: "


def convert(scene: Path, xml: Path) -> tuple[bool, list[str]]:
    # The repository's own scenes: the bunnies read ../shared/data, outside their folder.
    run = subprocess.run([str(REFLET), "convert", str(scene), "-o", str(xml), "--allow-outside"], capture_output=True, text=True)
    if run.returncode != 0:
        return False, [run.stderr.strip().removeprefix("error: ")]
    return True, [line.removeprefix(PREFIX) for line in run.stderr.splitlines() if line.startswith(PREFIX)]


def summary(warnings: list[str]) -> str:
    """One phrase per warning, the sampler's (only other noise) left out."""
    kept = [w.split(": ", 1)[-1] if w.startswith(("material", "object", "light")) else w for w in warnings]
    kept = [w for w in kept if "the same image, other noise" not in w]
    return "; ".join(dict.fromkeys(kept)) if kept else "exact"


def render_reflet(scene: Path, spp: int, out: Path, seed: int = 0) -> tuple[float, np.ndarray]:
    command = [str(REFLET), "render", str(scene), "-o", str(out), "--spp", str(spp), "--threads", str(THREADS),
               "--seed", str(seed), "--quiet", "--allow-outside"]
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start, read_exr(out)


def mitsuba_image(loaded, spp: int, seed: int, background: list[float] | None) -> np.ndarray:
    image = np.array(mi.render(loaded, spp=spp, seed=seed), dtype=np.float64)
    if background is not None and image.shape[-1] == 4:
        return image[..., :3] + (1.0 - image[..., 3:4]) * np.asarray(background)
    return image[..., :3]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--only", help="scenes whose path contains this")
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "reflet-cli"], cwd=REPO, check=True)
    set_up_mitsuba()
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for scene in sorted((REPO / "scenes").glob("*.toml")) + sorted((REPO / "scenes" / "seed").glob("*.toml")):
        rel = scene.relative_to(REPO).as_posix()
        if args.only and args.only not in rel:
            continue
        name = scene.stem
        xml = OUT / f"{name}.xml"
        ok, warnings = convert(scene, xml)
        if not ok:
            rows.append(f"| `{rel}` | not written: {warnings[0][:140]} | | | | | |")
            print(rows[-1], flush=True)
            continue
        background = tomllib.loads(scene.read_text()).get("render", {}).get("background")
        if background is not None and not any(background):
            background = None
        r_time, r_image = render_reflet(scene, args.spp, OUT / f"{name}.reflet.exr")
        loaded = mi.load_file(str(xml))
        m0 = mitsuba_image(loaded, args.spp, 0, background)
        start = time.perf_counter()
        m1 = mitsuba_image(loaded, args.spp, 1, background)
        m_time = time.perf_counter() - start
        _, r_again = render_reflet(scene, args.spp, OUT / f"{name}.reflet-seed1.exr", seed=1)
        error, floor, ratio, noise = comparison(r_image, r_again, m0, m1)
        save_png(r_image, OUT / f"{name}.reflet.png")
        save_png(m0, OUT / f"{name}.mitsuba.png")
        rows.append(
            f"| `{rel}` | {summary(warnings)} | {error:.4f} | {floor:.4f} | {ratio:.2f} | {noise} | {r_time:.2f} s / {m_time:.2f} s |"
        )
        print(rows[-1], flush=True)
    section = "\n".join([
        BEGIN,
        f"reflet's scenes written as Mitsuba XML by `reflet convert` and rendered by Mitsuba 3.9.1 (llvm_ad_rgb), "
        f"{args.spp} spp each, 2 threads, {datetime.date.today()} (`bash bench/peers/run.sh mitsuba-export --spp "
        f"{args.spp}`). RMSE of reflet's render of the TOML against Mitsuba's render of the XML over all pixels and "
        "channels (values clamped to [0, 10]); floor = √(n_r² + n_m²), what two unbiased renders differ by, each "
        "renderer's noise n measured against itself with another seed; ratio = RMSE / floor (≈ 1: noise alone); "
        "noise = n_r / n_m, reflet's noise against Mitsuba's at equal spp. The second column is what `reflet convert` reported Mitsuba cannot express (the sampler, which only "
        "changes the noise, left out). reflet's time is the whole process, Mitsuba's a warm `mi.render`; the machine "
        "is shared: times are indicative.",
        "",
        "| scene | written as (reflet convert's warnings) | RMSE | floor | ratio | noise | time reflet / Mitsuba |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
        *rows,
        END,
    ])
    print(section)
    if not args.no_doc:
        write_section(DOC, BEGIN, END, section, "## reflet's scenes rendered by Mitsuba 3 (`reflet convert`)")


if __name__ == "__main__":
    main()
