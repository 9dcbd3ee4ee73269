"""Directional albedo against θo for a few models and their furnace twins, with matplotlib.

    python examples/python/albedo_curve.py [--out albedo.png] [--samples 100000]

The numbers are those of `reflet brdf albedo --json` (same samples and seed); a furnace curve at 1 is
an energy-preserving model.
"""

import argparse

import numpy as np

import reflet

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="albedo.png")
parser.add_argument("--samples", type=int, default=100_000)
args = parser.parse_args()

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

theta = np.append(np.arange(0, 89.5, 5.0), 89.5)
fig, ax = plt.subplots(figsize=(7, 4))
for m in [
    reflet.Material(type="oren-nayar", model="eon", roughness=1.0, reflectance=0.8),
    reflet.Material(type="conductor", metal="gold", roughness=0.5),
    reflet.Material(type="cook-torrance", roughness=0.5, metalness=1, multiscatter=False),
]:
    mean, err = m.albedo(theta, samples=args.samples)
    white, _ = m.white().albedo(theta, samples=args.samples)
    line = ax.plot(theta, mean @ [0.2126, 0.7152, 0.0722], label=m.label)[0]
    ax.plot(theta, white @ [0.2126, 0.7152, 0.0722], "--", color=line.get_color(), label=f"{m.label} [white]")
ax.set_xlabel("θo (degrees)")
ax.set_ylabel("directional albedo (luminance)")
ax.set_ylim(0, 1.1)
ax.legend(fontsize=7)
fig.savefig(args.out, dpi=120, bbox_inches="tight")
print(f"{args.out}: albedo curves, {args.samples} samples per angle")
