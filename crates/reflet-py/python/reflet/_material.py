"""The BRDF laboratory over numpy arrays."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from . import _reflet
from ._arrays import float_array
from ._convert import to_json

__all__ = ["Material"]


def _label_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_label_value(x) for x in np.asarray(v).tolist()) + "]"
    if isinstance(v, np.generic):
        return _label_value(v.item())
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_label_value(x)}" for k, x in v.items()) + " }"
    return repr(v)


def _label(kind: str, params: dict) -> str:
    """The label ``reflet brdf`` gives the same material written inline: ``cook-torrance (roughness=0.3,
    metalness=1)``."""
    rest = ", ".join(f"{k}={_label_value(v)}" for k, v in params.items())
    return f"{kind} ({rest})" if rest else kind


def _directions(name: str, x: Any) -> np.ndarray:
    x = float_array(name, x)
    if x.ndim == 0 or x.shape[-1] != 3:
        raise ValueError(f"{name} has shape {x.shape}: give an array of shape (N, 3) (or (3,) for one vector)")
    return x


def _broadcast(a: np.ndarray, b: np.ndarray, names: tuple[str, str]) -> tuple[np.ndarray, np.ndarray]:
    try:
        lead = np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
    except ValueError:
        raise ValueError(
            f"{names[0]} has shape {a.shape} and {names[1]} {b.shape}: give arrays of the same shape (N, 3), "
            "or one direction (3,) against many"
        ) from None
    if a.shape[:-1] != lead:
        a = np.broadcast_to(a, lead + (3,))
    if b.shape[:-1] != lead:
        b = np.broadcast_to(b, lead + (3,))
    return a, b


class Material:
    """One reflectance model with constant parameters, for the BRDF laboratory.

    ``Material(type="cook-torrance", roughness=0.3, metalness=1)`` takes the fields of a scene file's
    ``[materials.NAME]`` table as keywords (see docs/scene-format.md), validated by the scene loader
    with its messages; ``Material.from_toml('type = "conductor", metal = "gold"')`` takes the text
    ``reflet brdf -m`` takes; ``scene.materials["gold"]`` takes a scene's.

    Directions are in the local shading frame, z along the normal, unit length, as float32 or float64
    arrays of shape (N, 3) (any leading shape, any strides; one direction (3,) broadcasts against
    many); ``wo`` points toward the viewer, ``wi`` toward the light. Results are float32 and equal the
    library's values (the numbers of ``reflet brdf ... --json``). Work runs in parallel with the GIL
    released.
    """

    __slots__ = ("_m",)

    def __init__(self, type: str, *, label: str | None = None, **params: Any) -> None:
        if not isinstance(type, str):
            raise TypeError('type must be a model name, e.g. "lambert", "cook-torrance", "conductor"')
        desc = {"type": type, **params}
        self._m = _reflet.material_from_value(to_json(desc, "material"), label or _label(type, params), "material")

    @classmethod
    def from_toml(cls, text: str, *, name: str = "material") -> "Material":
        """A material from the body of a TOML inline table, e.g. ``'type = "lambert", reflectance =
        0.8'``: what ``reflet brdf -m`` takes, with the same errors (line and column in ``text``) and
        the same label."""
        return cls._wrap(_reflet.material_from_toml(text, name))

    @classmethod
    def _wrap(cls, native: "_reflet.Material") -> "Material":
        m = cls.__new__(cls)
        m._m = native
        return m

    @property
    def label(self) -> str:
        """The name in tables; the validation battery's random numbers depend on it."""
        return self._m.label

    @property
    def model(self) -> str:
        """The model, e.g. ``"cook-torrance"``, ``"oren-nayar (eon)"``."""
        return self._m.model

    @property
    def energy(self) -> str:
        """``"preserving"``, ``"conserving"`` or ``"not conserving"`` (for white parameters)."""
        return self._m.energy

    @property
    def is_delta(self) -> bool:
        """Whether the model has only delta lobes (a mirror, smooth glass): eval and pdf are zero."""
        return self._m.is_delta

    @property
    def is_reciprocal(self) -> bool:
        """Whether f(wo, wi) = f(wi, wo)."""
        return self._m.is_reciprocal

    def to_dict(self) -> dict:
        """The description, as a scene file's material table."""
        return json.loads(self._m.to_json())

    def white(self) -> "Material":
        """The furnace twin: the same model with white parameters (reflectances and F = 1)."""
        return Material._wrap(self._m.white())

    def eval(self, wo: Any, wi: Any, out: np.ndarray | None = None) -> np.ndarray:
        """f(wo, wi) in sr⁻¹, without the cosine factor: float32 (N, 3). Zero below the surface.

        ``out``, a C-contiguous float32 array of the result's shape, receives the values and is
        returned, as numpy's ``out=`` does: calls in a loop then reuse one buffer instead of allocating
        (and the system zeroing) a new one each time. Its contents are unspecified if the call raises."""
        wo, wi = _broadcast(_directions("wo", wo), _directions("wi", wi), ("wo", "wi"))
        return self._m.eval(wo, wi, out)

    def pdf(self, wo: Any, wi: Any, out: np.ndarray | None = None) -> np.ndarray:
        """The solid-angle density with which :meth:`sample` draws ``wi``, sr⁻¹: float32 (N,).
        ``out`` as for :meth:`eval`."""
        wo, wi = _broadcast(_directions("wo", wo), _directions("wi", wi), ("wo", "wi"))
        return self._m.pdf(wo, wi, out)

    def sample(self, wo: Any, u: Any = None, *, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Draws an incident direction for each ``wo``.

        ``u`` (N, 3) holds uniform numbers in [0, 1): the first picks the lobe, the other two the
        direction in it. Without ``u``, the numbers of the albedo estimator for ``seed`` are used.
        Returns ``(wi, weight, pdf)``: float32 (N, 3), f·cos θi / pdf (N, 3) and pdf (N,); a sample
        that fails (below the surface) is all zeros.
        """
        wo = _directions("wo", wo)
        if u is None:
            n = int(np.prod(wo.shape[:-1], dtype=np.int64))
            u = _reflet.Material.random(n, int(seed)).reshape(wo.shape[:-1] + (3,))
        else:
            u = _directions("u", u)
        wo, u = _broadcast(wo, u, ("wo", "u"))
        return self._m.sample(wo, u)

    def albedo(self, theta_o: Any, samples: int = 100_000, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """The directional albedo ∫ f cos θi dωi at outgoing angles ``theta_o`` (degrees from the
        normal, φ = 0), by importance-sampled Monte Carlo: ``(mean, std_error)``, float32 (N, 3) each
        ((3,) for one angle). The numbers of ``reflet brdf albedo --json`` for the same samples and
        seed."""
        t = np.asarray(theta_o, dtype=np.float64)
        mean, err = self._m.albedo(t.reshape(-1).tolist(), int(samples), int(seed))
        if t.ndim == 0:
            return mean[0], err[0]
        return mean.reshape(t.shape + (3,)), err.reshape(t.shape + (3,))

    def check(self, samples: int = 100_000, seed: int = 7) -> dict:
        """Runs the validation battery (χ² of sample against pdf, sample/eval/pdf agreement, pdf > 0
        where f > 0, reciprocity, albedo bounds, finiteness) on the material and on its furnace twin.

        Returns what ``reflet brdf check --json`` writes for the same material, samples and seed:
        ``{"passed": bool, "pass": n, "fail": n, "reported": n, "results": [...]}``, each result with
        its ``case``, ``check``, ``theta_o``, ``verdict``, ``value``, ``threshold`` and ``detail``.
        """
        report, _notes = self._m.check(int(samples), int(seed))
        return json.loads(report)

    def __repr__(self) -> str:
        return f"reflet.Material({self.label!r})"
