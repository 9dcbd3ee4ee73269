"""Polar lobes of a few models in the plane of incidence, plotted with matplotlib from Material.eval.

    python examples/python/polar_lobe.py [--out lobes.png] [--theta-i 45]

f·cos θo against θo for light from θi, as `reflet brdf plot` draws it (matplotlib is needed:
pip install matplotlib).
"""

import argparse

import numpy as np

import reflet

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="lobes.png")
parser.add_argument("--theta-i", type=float, default=45.0)
args = parser.parse_args()

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

materials = [
    reflet.Material(type="lambert", reflectance=0.8),
    reflet.Material(type="oren-nayar", model="eon", roughness=0.8, reflectance=0.8),
    reflet.Material(type="plastic", diffuse=0.4, specular=0.2, shininess=32),
    reflet.Material(type="conductor", metal="gold", roughness=0.3),
]
theta_o = np.radians(np.linspace(-89.5, 89.5, 721))
wo = np.stack([np.sin(theta_o), np.zeros_like(theta_o), np.cos(theta_o)], axis=1)
t_i = np.radians(args.theta_i)
wi = np.array([-np.sin(t_i), 0.0, np.cos(t_i)])

fig = plt.figure(figsize=(7, 4.5))
ax = fig.add_subplot(projection="polar")
ax.set_theta_zero_location("N")
ax.set_thetamin(-90)
ax.set_thetamax(90)
for m in materials:
    f = m.eval(wo, wi)
    luminance = f @ np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
    ax.plot(theta_o, luminance * np.cos(theta_o), label=m.label)
ax.set_title(f"f·cos θo, light at θi = {args.theta_i:g}°")
ax.legend(loc="lower left", fontsize=8, bbox_to_anchor=(-0.1, -0.15))
fig.savefig(args.out, dpi=120, bbox_inches="tight")
print(f"{args.out}: {len(materials)} lobes")
