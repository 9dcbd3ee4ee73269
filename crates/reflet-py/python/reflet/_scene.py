"""Scenes: loading, parameters, rendering, saving."""

from __future__ import annotations

import datetime
import json
import os
from collections.abc import Iterator, Mapping, MutableMapping
from typing import Any, Callable, Union

import numpy as np

from . import _progress, _reflet
from ._arrays import float_array
from ._convert import to_json
from ._errors import RenderInterrupted
from ._material import Material

PathLike = Union[str, "os.PathLike[str]"]
Value = Any

__all__ = ["Scene", "Parameters", "load", "loads", "load_dict", "write_image"]


def load(path: PathLike, *, allow_outside: bool = False) -> "Scene":
    """Reads, validates and builds the scene file at ``path``.

    Every format the command line reads is accepted (TOML, and JSON with the same schema, by the
    extension), through the same loader: meshes, textures and environment maps are read relative to
    the file's folder, and must lie inside it unless ``allow_outside`` (the command line's
    ``--allow-outside``); a bad file raises :class:`reflet.SceneError` with the command line's message
    (file, line, column, what to do).
    """
    return Scene(_reflet.load(os.fspath(path), allow_outside))


def loads(
    text: str, format: str = "toml", *, base_dir: PathLike = ".", name: str = "<string>", allow_outside: bool = False
) -> "Scene":
    """Builds a scene from the text of a scene file (``format`` ``"toml"`` or ``"json"``).

    Files the scene names are looked for in ``base_dir`` (and must lie inside it unless
    ``allow_outside``); ``name`` stands for the file in errors.
    """
    return Scene(_reflet.loads(text, format, name, os.fspath(base_dir), allow_outside))


def load_dict(scene: Mapping[str, Any], *, base_dir: PathLike = ".", name: str = "<dict>") -> "Scene":
    """Builds a scene from a dict with the scene file's schema (what ``Scene.to_dict()`` gives).

    Arrays may be lists, tuples or numpy arrays. Errors name the key, e.g.
    ``<dict>: materials.gold.roughness: 1.5 is not in [0, 1]``.
    """
    return Scene(_reflet.load_value(to_json(scene), name, os.fspath(base_dir)))


def write_image(path: PathLike, image: Any, display: str = "srgb") -> None:
    """Writes a linear float image, (H, W, 3) or (H, W) grey, to ``path`` atomically.

    ``.png``: 8-bit, encoded with the sRGB curve (``display="srgb"``) or clamped linear values
    (``"linear"``, as the seed's figures were written); ``.exr``: 32-bit float linear. The bytes are
    those ``reflet render`` writes for the same pixels. The file appears whole or not at all.
    """
    a = float_array("image", image)
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    _reflet.write_image(os.fspath(path), a, display)


def _seconds(t: Union[None, float, int, datetime.timedelta]) -> float | None:
    if t is None:
        return None
    if isinstance(t, datetime.timedelta):
        return t.total_seconds()
    if isinstance(t, (int, float)) and not isinstance(t, bool):
        return float(t)
    raise TypeError(f"time_limit must be seconds (a number) or a datetime.timedelta, not {type(t).__name__}")


class Scene:
    """A scene ready to render, with its description and its parameters.

    Make one with :func:`reflet.load`, :func:`reflet.loads` or :func:`reflet.load_dict`. It renders
    into numpy arrays (:meth:`render`), lists and changes its parameters by key
    (:meth:`parameters`, ``scene[key] = value``, :meth:`update`), rebuilding only what a change needs,
    and hands its materials to the BRDF laboratory (``scene.materials["gold"]``).
    """

    __slots__ = ("_s", "last_report")

    def __init__(self, native: "_reflet.Scene") -> None:
        self._s = native
        #: The report of the last render (see :meth:`render`), or None.
        self.last_report: dict | None = None

    # -- rendering ------------------------------------------------------------------------------

    def render(
        self,
        spp: int | None = None,
        seed: int | None = None,
        threads: int | None = None,
        time_limit: Union[None, float, datetime.timedelta] = None,
        progress: Union[bool, Callable[[int, int], object]] = False,
        aovs: list[str] | None = None,
    ):
        """Renders the scene and returns its linear image, float32 (H, W, 3).

        The image is the one ``reflet render`` writes for the same scene and seed, to the bit (the EXR
        holds these values; :func:`reflet.write_image` writes the same PNG), whatever ``threads``. The
        array is numpy's own (``image.flags.owndata``): the film is developed straight into it.

        Args:
            spp: samples per pixel for this render (default: the scene's ``render.spp``).
            seed: seed of the random numbers for this render (default: the scene's ``render.seed``).
            threads: worker threads (default: one per core). The image does not depend on it.
            time_limit: stop after the pass that ends past this many seconds (or a ``timedelta``); the
                image then holds the passes done (``last_report["samples_per_pixel"]``).
            progress: ``True`` shows a progress bar (tqdm's, in a terminal or Jupyter, when tqdm is
                installed; else a plain line on stderr); a callable is called with
                ``(passes_done, passes_total)``; an exception it raises stops the render.
            aovs: auxiliary images to take with the same samples, among ``"albedo"``, ``"normal"``,
                ``"depth"``: then a dict ``{"image": ..., "albedo": ..., ...}`` is returned, each
                float32 (H, W, 3) (depth in its three channels alike).

        The GIL is released while rendering, so other Python threads run. Ctrl-C stops the render
        within a fraction of a second and raises :class:`reflet.RenderInterrupted` (a
        ``KeyboardInterrupt``) whose ``image`` holds the passes completed; ``scene.last_image`` keeps
        it too.

        Raises:
            SceneError: ``spp`` or ``seed`` out of range (the file's own checks and messages).
            RenderInterrupted: on Ctrl-C.
        """
        bar = None
        callback = None
        if progress is True:
            callback = bar = _progress.bar(0)
        elif callable(progress):
            callback = progress
        elif progress not in (False, None):
            raise TypeError("progress must be True, False or a callable (passes_done, passes_total)")
        if aovs is not None and (isinstance(aovs, str) or not all(isinstance(a, str) for a in aovs)):
            raise TypeError('aovs must be a list of names, e.g. ["albedo", "normal", "depth"]')
        try:
            image, aov_images, report = self._s.render(
                spp, seed, threads, _seconds(time_limit), callback, list(aovs or [])
            )
        except BaseException as e:
            report = getattr(e, "report", None)
            if report is not None:
                self.last_report = report
            if not isinstance(e, KeyboardInterrupt):
                raise
            report = report or {}
            done, total = report.get("samples_per_pixel", 0), report.get("spp", 0)
            message = (
                f"render interrupted: the image holds {done} of {total} samples per pixel"
                if done
                else "render interrupted before its first pass ended: no image"
            )
            raise RenderInterrupted(message, getattr(e, "image", None), getattr(e, "aovs", None), report) from None
        finally:
            if bar is not None:
                bar.close()
        self.last_report = report
        if callable(progress) and progress is not True:
            passes = report["passes"]
            progress(passes, passes)
        if aovs:
            return {"image": image, **aov_images}
        return image

    @property
    def last_image(self) -> np.ndarray | None:
        """The last image rendered (the passes done, if it was interrupted), or None."""
        return self._s.last_image

    # -- parameters -----------------------------------------------------------------------------

    def parameters(self) -> "Parameters":
        """The scene's parameters: a mapping from keys that name the file's fields to their values.

        Keys are written as TOML would: ``"materials.gold.roughness"``, ``"lights[0].intensity"``,
        ``"camera.position"``, ``"render.spp"``, ``"objects[2].shape.center"``. Set values in it and
        apply them with ``params.update()`` or ``scene.update(params)``::

            params = scene.parameters()
            for r in np.linspace(0, 1, 11):
                params["materials.gold.roughness"] = r
                params.update()                    # rebuilds the one material
                images.append(scene.render())
        """
        return Parameters(self, json.loads(self._s.parameters()))

    def update(self, changes: Union["Parameters", Mapping[str, Value], None] = None) -> list[str]:
        """Applies changed parameters (a :class:`Parameters` or a dict ``{key: value}``).

        Every value is validated as the file's would be, with the same messages; on an error nothing
        changes. Only what the change needs is rebuilt: render settings, the camera, the integrator and
        untextured materials in place; anything else by rebuilding the scene from its description,
        reusing the meshes, textures and environment maps already read. Returns what was rebuilt, e.g.
        ``["materials.gold"]`` (empty when nothing changed).
        """
        if changes is None:
            return []
        if isinstance(changes, Parameters):
            pairs = changes._changes()
        elif isinstance(changes, Mapping):
            pairs = list(changes.items())
        else:
            raise TypeError(f"update takes a Parameters or a dict of {{key: value}}, not {type(changes).__name__}")
        for key, _v in pairs:
            if not isinstance(key, str):
                raise TypeError(f"parameter keys are strings, not {type(key).__name__}")
        rebuilt = self._s.update(to_json([[k, v] for k, v in pairs]))
        if isinstance(changes, Parameters):
            changes._applied()
        return rebuilt

    def __getitem__(self, key: str) -> Value:
        """The value of parameter ``key`` (e.g. ``scene["materials.gold.roughness"]``)."""
        if not isinstance(key, str):
            raise TypeError("parameter keys are strings, e.g. 'materials.gold.roughness'")
        return json.loads(self._s.get(key))

    def __setitem__(self, key: str, value: Value) -> None:
        """Sets one parameter and rebuilds what it changes (``scene.update({key: value})``)."""
        self.update({key: value})

    # -- description ----------------------------------------------------------------------------

    def to_dict(self) -> dict:
        """The description as a dict with the scene file's schema (defaults written out);
        ``reflet.load_dict(scene.to_dict())`` builds the same scene."""
        return json.loads(self._s.to_json())

    def save(self, path: PathLike) -> None:
        """Writes the description to ``path`` (``.toml`` or ``.json``), atomically. The file the scene
        was read from is never overwritten."""
        self._s.save(os.fspath(path))

    @property
    def materials(self) -> "Materials":
        """The scene's materials by name, as :class:`reflet.Material` (constant parameters only)."""
        return Materials(self)

    # -- facts ----------------------------------------------------------------------------------

    @property
    def name(self) -> str:
        """The file's name, as errors give it."""
        return self._s.name

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self._s.size

    @property
    def width(self) -> int:
        return self._s.size[0]

    @property
    def height(self) -> int:
        return self._s.size[1]

    @property
    def spp(self) -> int:
        """Samples per pixel of a render without ``spp=``."""
        return self._s.spp

    @property
    def seed(self) -> int:
        return self._s.seed

    @property
    def display(self) -> str:
        """``"srgb"`` or ``"linear"``: how the scene's PNG encodes its values (``render.display``)."""
        return self._s.display

    @property
    def base_dir(self) -> str:
        """The folder the scene's meshes, textures and environment images are read from."""
        return os.fspath(self._s.base_dir)

    @property
    def content_hash(self) -> int:
        """The hash of everything that changes the image but the sample count and seed (what a
        checkpoint of the scene records)."""
        return self._s.content_hash

    @property
    def warnings(self) -> list[str]:
        """What the build noticed without stopping (an absent MTL file, a skipped light)."""
        return self._s.warnings

    def __repr__(self) -> str:
        w, h = self.size
        return f"<reflet.Scene {self.name!r} {w}×{h}, {self.spp} spp>"


class Parameters(MutableMapping):
    """A snapshot of a scene's parameters, key → value, that remembers what was changed.

    Changing a value here changes nothing until ``params.update()`` (or ``scene.update(params)``)
    applies it; values changed in place (``params["camera.position"][0] = 2``) count too. Keys not
    listed (a field the file leaves at its default, such as ``"objects[0].transform"``) may be set;
    whether they exist is checked on update, with the file's message.
    """

    def __init__(self, scene: Scene, items: list) -> None:
        self._scene = scene
        self._values: dict[str, Value] = {k: v for k, v in items}
        self._original: dict[str, str] = {k: json.dumps(v) for k, v in items}
        self._added: list[str] = []

    def __getitem__(self, key: str) -> Value:
        try:
            return self._values[key]
        except KeyError:
            raise KeyError(f"{key!r}: no such parameter (scene.parameters().keys() lists them)") from None

    def __setitem__(self, key: str, value: Value) -> None:
        if not isinstance(key, str):
            raise TypeError("parameter keys are strings, e.g. 'materials.gold.roughness'")
        if key not in self._values:
            self._added.append(key)
        self._values[key] = value

    def __delitem__(self, key: str) -> None:
        raise TypeError("parameters cannot be deleted; set them to another value")

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def _changes(self) -> list:
        out = []
        for k, v in self._values.items():
            if k in self._original and to_json(v, k) == to_json(json.loads(self._original[k])):
                continue
            out.append((k, v))
        return out

    def _applied(self) -> None:
        fresh = json.loads(self._scene._s.parameters())
        self._values = {k: v for k, v in fresh}
        self._original = {k: json.dumps(v) for k, v in fresh}
        self._added = []

    def changed(self) -> list[str]:
        """The keys whose values differ from the scene's."""
        return [k for k, _ in self._changes()]

    def update(self, values: Union[Mapping[str, Value], None] = None, **kwargs: Any) -> list[str]:  # type: ignore[override]
        """Sets ``values`` (if given) and applies every change to the scene (Mitsuba's
        ``params.update()``); returns what was rebuilt."""
        if values is not None:
            for k, v in dict(values).items():
                self[k] = v
        for k, v in kwargs.items():
            self[k] = v
        return self._scene.update(self)

    def __repr__(self) -> str:
        lines = ", ".join(f"{k!r}: {v!r}" for k, v in list(self._values.items())[:8])
        more = "" if len(self._values) <= 8 else f", … ({len(self._values)} parameters)"
        return f"Parameters({{{lines}{more}}})"


class Materials(Mapping):
    """A scene's materials by name, as laboratory materials (:class:`reflet.Material`)."""

    def __init__(self, scene: Scene) -> None:
        self._scene = scene

    def __getitem__(self, name: str) -> Material:
        if not isinstance(name, str) or name not in self._scene._s.material_names:
            if not isinstance(name, str):
                raise KeyError(name)
            try:
                self._scene._s.material(name)
            except Exception as e:  # the scene's message, with its suggestion
                raise KeyError(str(e)) from None
        return Material._wrap(self._scene._s.material(name))

    def __iter__(self) -> Iterator[str]:
        return iter(self._scene._s.material_names)

    def __len__(self) -> int:
        return len(self._scene._s.material_names)
