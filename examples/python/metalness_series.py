"""The seed's Figure 4: Cook-Torrance gold at metalness 0, 0.5 and 1, side by side.

    python examples/python/metalness_series.py [--out figure4.png]

One scene loaded once; each image changes `materials.sphere.metalness` (rebuilt in place), and the
result equals rendering the seed's three scene files (scenes/seed/fig4*.toml).
"""

import argparse
from pathlib import Path

import numpy as np

import reflet

REPO = Path(__file__).resolve().parents[2]

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="figure4.png")
args = parser.parse_args()

scene = reflet.load(REPO / "scenes/seed/fig4a-cook-torrance-metal0.toml")
images = []
for metalness in [0, 0.5, 1]:
    scene["materials.sphere.metalness"] = metalness
    images.append(scene.render())
reflet.write_image(args.out, np.concatenate(images, axis=1), display=scene.display)
print(f"{args.out}: metalness 0, 0.5, 1 ({scene.width}×{scene.height} each, {scene.spp} spp)")
