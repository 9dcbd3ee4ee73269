"""Scene bundles: a scene's description and the bytes of every file it reads, shipped to Dask workers
so that they need no shared file system, keyed by the scene's content hash.

A bundle is made on the client (:func:`make`) and opened on a worker (:func:`open_scene`): its files
are written under a private temporary folder at the paths the scene names, the scene is built there,
and its content hash (which covers the description and every mesh, texture and environment image's
bytes) must equal the bundle's key, else the task is refused (:class:`BundleError`). A worker opens
each bundle once and keeps the built scene for the tasks that follow.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any
from urllib.parse import unquote

__all__ = ["Bundle", "BundleError", "make", "open_scene"]

#: Scenes a worker process keeps built (the most recent).
KEEP = 2
#: Largest bundle made (the sum of its files' sizes): a scene bigger than this wants a shared store.
MAX_BYTES = 4 << 30


class BundleError(ValueError):
    """A bundle that cannot be made, or whose content does not match its key."""


@dataclass(frozen=True)
class Bundle:
    """A scene as it travels: ``content_hash`` (the library's, the bundle's key), the scene's ``name``,
    its description as JSON text, its ``files`` as (relative POSIX path, bytes) pairs, and ``digest``,
    the SHA-256 of all of them."""

    content_hash: int
    name: str
    description: str
    files: tuple[tuple[str, bytes], ...]
    digest: str

    @property
    def nbytes(self) -> int:
        return len(self.description) + sum(len(b) for _, b in self.files)


def _digest(content_hash: int, name: str, description: str, files) -> str:
    h = hashlib.sha256()
    for part in (str(content_hash).encode(), name.encode(), description.encode()):
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    for path, data in files:
        h.update(len(path).to_bytes(8, "little"))
        h.update(path.encode())
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


# -- making a bundle -------------------------------------------------------------------------------

_OBJ_REFS = re.compile(r"^\s*mtllib\s+(.+?)\s*$", re.M)
_MTL_REFS = re.compile(r"^\s*(?:map_\w+|bump|disp|decal|norm|refl)\s+(.+?)\s*$", re.M)


def _strings(value: Any):
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for v in value.values():
            yield from _strings(v)
    elif isinstance(value, (list, tuple)):
        for v in value:
            yield from _strings(v)


def _referenced(path: Path, data: bytes) -> list[str]:
    """The files a mesh or material file names, relative to its folder (MTL files, textures, buffers)."""
    suffix = path.suffix.lower()
    text = data.decode("utf-8", "replace") if suffix in (".obj", ".mtl", ".gltf") else ""
    if suffix == ".obj":
        return [name for line in _OBJ_REFS.findall(text) for name in line.split()]
    if suffix == ".mtl":
        # The file name is the last word (options such as `-bm 0.5` come before it).
        return [line.split()[-1] for line in _MTL_REFS.findall(text) if line.split()]
    if suffix == ".gltf":
        try:
            doc = json.loads(text)
        except ValueError:
            return []
        uris = [b.get("uri") for b in doc.get("buffers", []) + doc.get("images", []) if isinstance(b, dict)]
        return [unquote(u) for u in uris if isinstance(u, str) and not u.startswith("data:")]
    return []


def make(scene) -> Bundle:
    """The bundle of ``scene`` (a :class:`reflet.Scene`): its description and the files it reads.

    The files are the description's strings that name a regular file inside the scene's folder, and
    the files those name in turn (an OBJ's MTL files and their textures, a glTF's buffers and images).
    A file the scene reads that is missed here makes the worker's build fail with the loader's own
    message (file not found), never a different image: the worker checks the content hash.
    """
    base = Path(scene.base_dir).resolve()
    description = json.dumps(scene.to_dict(), sort_keys=True)
    found: dict[str, bytes] = {}
    total = 0

    def add(reference: str, folder: Path) -> None:
        nonlocal total
        if not reference or "\0" in reference or len(reference) > 4096:
            return
        candidate = Path(reference)
        if candidate.is_absolute():
            return
        path = (folder / candidate).resolve()
        try:
            relative = path.relative_to(base).as_posix()
        except ValueError:
            return  # outside the scene's folder, which the loader does not read
        if relative in found or not path.is_file():
            return
        data = path.read_bytes()
        total += len(data)
        if total > MAX_BYTES:
            raise BundleError(
                f"{scene.name}: the scene's files exceed {MAX_BYTES >> 30} GiB: put them on a file system "
                "the workers share and render there"
            )
        found[relative] = data
        for inner in _referenced(path, data):
            add(inner, path.parent)

    for value in _strings(scene.to_dict()):
        add(value, base)
    files = tuple(sorted(found.items()))
    content_hash = scene.content_hash
    return Bundle(content_hash, scene.name, description, files, _digest(content_hash, scene.name, description, files))


# -- opening a bundle (on a worker) ----------------------------------------------------------------

_opened: dict[int, tuple[Any, Bundle]] = {}
_lock = threading.Lock()


def _safe(relative: str) -> PurePosixPath:
    """A bundle path as a relative path inside the scene's folder; refuses any other."""
    p = PurePosixPath(relative)
    if p.is_absolute() or not p.parts or any(part in ("..", ".", "") for part in p.parts):
        raise BundleError(f"bundle file {relative!r}: not a relative path inside the scene's folder: refused")
    return p


def _verify(bundle: Bundle, content_hash: int) -> None:
    if not isinstance(bundle, Bundle):
        raise BundleError(f"a task's scene must be a reflet bundle, not {type(bundle).__name__}")
    if bundle.content_hash != content_hash:
        raise BundleError(
            f"{bundle.name}: the bundle is of scene {bundle.content_hash:016x}, the task of {content_hash:016x}"
        )
    if _digest(bundle.content_hash, bundle.name, bundle.description, bundle.files) != bundle.digest:
        raise BundleError(f"{bundle.name}: the bundle's bytes do not match its digest: refused")


def open_scene(bundle: Bundle, content_hash: int):
    """The scene of ``bundle``, built once per process and kept; refuses a bundle that is not the one
    ``content_hash`` names, or whose content is not what its digest says.

    The tasks of a render share one bundle object on a worker, checked once; another object is checked
    again (its SHA-256), and built again unless its digest is the one built before."""
    from ._scene import load_dict

    with _lock:
        opened = _opened.get(content_hash)
        if opened is not None and opened[1] is bundle:
            return opened[0]
        _verify(bundle, content_hash)
        if opened is not None and opened[1].digest == bundle.digest:
            _opened[content_hash] = (opened[0], bundle)
            return opened[0]
        # The files are needed only while the scene is built (it keeps what it read in memory).
        root = tempfile.mkdtemp(prefix=f"reflet-{content_hash:016x}-")
        try:
            folder = Path(root, "scene")
            folder.mkdir()
            for relative, data in bundle.files:
                path = folder.joinpath(*_safe(relative).parts)
                path.parent.mkdir(parents=True, exist_ok=True)
                with open(path, "xb") as f:
                    f.write(data)
            scene = load_dict(json.loads(bundle.description), base_dir=folder, name=bundle.name)
        finally:
            shutil.rmtree(root, ignore_errors=True)
        if scene.content_hash != content_hash:
            raise BundleError(
                f"{bundle.name}: the scene built from the bundle has content hash {scene.content_hash:016x}, "
                f"not {content_hash:016x}: refused (its files differ from the client's)"
            )
        _opened[content_hash] = (scene, bundle)
        # A long-lived worker renders scene after scene: it keeps the last few only.
        while len(_opened) > KEEP:
            del _opened[next(iter(_opened))]
        return scene


def forget() -> None:
    """Drops the scenes opened in this process (tests)."""
    with _lock:
        _opened.clear()
