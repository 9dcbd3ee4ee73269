"""A roughness sweep of the seed's Figure 4 gold sphere, saved as a contact sheet.

    python examples/python/roughness_sweep.py [--out sweep.png] [--spp 16]

Eleven renders at roughness 0, 0.1, … 1: each changes one parameter, which rebuilds only that material.
"""

import argparse
from pathlib import Path

import numpy as np

import reflet

REPO = Path(__file__).resolve().parents[2]

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="sweep.png")
parser.add_argument("--spp", type=int, default=16)
args = parser.parse_args()

scene = reflet.load(REPO / "scenes/seed/fig4c-cook-torrance-metal1.toml")
scene.update({"render.width": 240, "render.height": 160})
params, images = scene.parameters(), []
for r in np.linspace(0, 1, 11):
    params["materials.sphere.roughness"] = r
    params.update()
    images.append(scene.render(spp=args.spp))

# One row of eleven tiles, a thin white line between them.
h, w, _ = images[0].shape
sheet = np.ones((h, 11 * w + 10 * 2, 3), dtype=np.float32)
for i, image in enumerate(images):
    sheet[:, i * (w + 2) : i * (w + 2) + w] = image
reflet.write_image(args.out, sheet, display=scene.display)
print(f"{args.out}: roughness 0 … 1 in 11 steps, {args.spp} spp each")
