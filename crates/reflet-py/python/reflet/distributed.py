"""Renders split over a Dask cluster, byte-identical to a local render.

    from dask.distributed import Client
    import reflet, reflet.distributed

    client = Client("tcp://scheduler:8786")          # or Client(LocalCluster(...))
    scene = reflet.load("scenes/cornell.toml")
    image = reflet.distributed.render(scene, client, spp=4096, tasks=64)

A render takes its samples in passes over the whole image (``reflet.render.pass_size``). The passes
are split into ``tasks`` contiguous ranges; each task renders its range on a worker, one film of
per-pixel ``float64`` sums per pass, and the client adds the passes in pass order, exactly as a local
render adds them, so the image is the local render's bit for bit whatever the number of workers, the
tasks and the order they finish in.

The scene travels once per worker as a bundle (its description and the bytes of every file it reads,
keyed by its content hash; :mod:`reflet._bundle`), so workers need no shared file system, only the
same ``reflet`` package. A worker that dies loses its task, which Dask runs again elsewhere. With
``checkpoint=`` the client saves the merged sums in the command line's checkpoint format, so a render
started here resumes with ``reflet render --resume`` and the other way round. See docs/distributed.md.
"""

from __future__ import annotations

import datetime
import os
import time
import uuid
from dataclasses import dataclass, field
from typing import Any, Callable, Union

import numpy as np

from . import _bundle, _progress, _reflet
from ._errors import RenderInterrupted

__all__ = ["Bundle", "BundleError", "Film", "bundle", "render", "render_film", "split"]

Bundle = _bundle.Bundle
BundleError = _bundle.BundleError
#: The bundle of a scene: its description and the bytes of the files it reads (see :mod:`reflet._bundle`).
bundle = _bundle.make

PathLike = Union[str, "os.PathLike[str]"]


def split(first: int, end: int, tasks: int) -> list[tuple[int, int]]:
    """Passes ``first..end`` in ``tasks`` contiguous ranges whose lengths differ by one at most
    (fewer ranges when there are fewer passes)."""
    n = end - first
    tasks = max(1, min(tasks, n))
    out, start = [], first
    for i in range(tasks):
        length = n // tasks + (1 if i < n % tasks else 0)
        out.append((start, start + length))
        start += length
    return out


@dataclass
class Film:
    """The merged sums of a distributed render: ``sums`` float64 (H, W, 3), the first ``samples``
    samples per pixel of a render of ``spp``; ``report`` as :meth:`reflet.Scene.render` gives it."""

    sums: np.ndarray
    samples: int
    spp: int
    seed: int
    report: dict = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        return self.samples == self.spp

    def image(self) -> np.ndarray:
        """The linear float32 (H, W, 3) image: the values a local render of these samples gives."""
        return _reflet.develop(self.sums, self.samples)


@dataclass(frozen=True)
class _Done:
    first: int
    end: int
    sums: np.ndarray
    invalid: int
    first_invalid: Any
    rays: int


def _worker_threads() -> int | None:
    """The threads of the Dask worker this runs on (its ``nthreads``), so a render uses what the
    worker was given rather than every core."""
    try:
        from distributed import get_worker

        return get_worker().state.nthreads
    except (ImportError, ValueError, AttributeError):
        return None


def _task(content_hash: int, bundle: _bundle.Bundle, spp: int, seed: int, first: int, end: int, threads):
    """A task: passes ``first..end`` of the render, one film per pass (runs on a worker)."""
    scene = _bundle.open_scene(bundle, content_hash)
    sums, invalid, first_invalid, rays = _reflet.render_pass_films(
        scene._s, first, end, spp, seed, threads or _worker_threads()
    )
    return _Done(first, end, sums, invalid, first_invalid, rays)


def _seconds(name: str, t: Union[None, float, int, datetime.timedelta]) -> float | None:
    if t is None:
        return None
    if isinstance(t, datetime.timedelta):
        t = t.total_seconds()
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not t >= 0:
        raise ValueError(f"{name}={t!r}: give seconds ≥ 0 (a number) or a datetime.timedelta")
    return float(t)


def render_film(
    scene,
    client=None,
    *,
    spp: int | None = None,
    seed: int | None = None,
    tasks: int | None = None,
    threads: int | None = None,
    time_limit: Union[None, float, datetime.timedelta] = None,
    checkpoint: PathLike | None = None,
    checkpoint_every: Union[float, datetime.timedelta] = 60.0,
    resume: PathLike | None = None,
    progress: Union[bool, Callable[[int, int], object]] = False,
    bundle: _bundle.Bundle | None = None,
) -> Film:
    """Renders ``scene`` on the Dask cluster of ``client`` and returns the merged sums (a :class:`Film`).

    Args:
        scene: a :class:`reflet.Scene`.
        client: a ``dask.distributed.Client`` (default: the current one, ``distributed.get_client()``).
        spp, seed: as for :meth:`reflet.Scene.render` (default: the scene's, or the checkpoint's).
        tasks: how many tasks the passes are split into (default: four per worker thread; at most one
            per pass). More tasks balance better and lose less with a worker; each costs a few ms and
            moves its passes' sums (H × W × 24 bytes a pass) to the client.
        threads: threads per task (default: the worker's ``nthreads``).
        time_limit: stop once this many seconds have passed: outstanding tasks are cancelled, and the
            film holds the passes merged so far.
        checkpoint: save the merged sums there (the CLI's checkpoint format) every ``checkpoint_every``
            seconds and at the end, so that a crashed or interrupted client resumes.
        resume: continue from this checkpoint (the CLI's or this function's); spp and seed are its.
        progress: ``True`` for a bar over the passes as tasks finish, or a callable
            ``(passes_done, passes_total)``.
        bundle: the scene's bundle made earlier by ``reflet.distributed.bundle(scene)`` (default: made
            now from the files on disk), e.g. to render it again without reading them.

    Ctrl-C (or an exception from the ``progress`` callable) cancels the outstanding tasks, saves the
    checkpoint, and raises :class:`reflet.RenderInterrupted` whose ``image`` holds the passes merged.
    """
    if client is None:
        from distributed import get_client

        client = get_client()
    every = _seconds("checkpoint_every", checkpoint_every)
    limit = _seconds("time_limit", time_limit)
    if resume is not None:
        _, _, _, ck_spp, ck_seed = _reflet.checkpoint_header(os.fspath(resume))
        spp = ck_spp if spp is None else spp
        seed = ck_seed if seed is None else seed
    spp = scene.spp if spp is None else spp
    seed = scene.seed if seed is None else seed
    n_passes, pass_size = _reflet.pass_layout(spp)
    width, height = scene.size
    sums = np.zeros((height, width, 3), dtype=np.float64)
    samples, invalid, first_invalid = 0, 0, None
    if resume is not None:
        sums, samples, invalid, first_invalid = _reflet.read_checkpoint(os.fspath(resume), scene._s, spp, seed)
    first_pass = -(-samples // pass_size)
    if tasks is None:
        threads_total = sum(client.nthreads().values()) or 1
        tasks = 4 * threads_total
    if not isinstance(tasks, int) or isinstance(tasks, bool) or tasks < 1:
        raise ValueError(f"tasks={tasks!r}: give a whole number of tasks ≥ 1")
    ranges = split(first_pass, n_passes, tasks) if first_pass < n_passes else []

    bar = _progress.bar(n_passes) if progress is True else None
    callback = bar if bar is not None else (progress if callable(progress) else None)
    start = time.monotonic()
    report = {
        "samples_per_pixel": samples,
        "spp": spp,
        "passes": 0,
        "rays": 0,
        "tasks": len(ranges),
        "stopped": False,
        "cancelled": False,
    }

    def save() -> None:
        if checkpoint is not None and samples > 0:
            _reflet.write_checkpoint(os.fspath(checkpoint), scene._s, sums, samples, spp, seed, invalid, first_invalid)

    futures = []
    try:
        if ranges:
            from distributed import as_completed

            made = bundle if bundle is not None else _bundle.make(scene)
            if made.content_hash != scene.content_hash:
                raise ValueError(
                    f"bundle: it is of scene {made.content_hash:016x}, not of this one ({scene.content_hash:016x})"
                )
            shipped = client.scatter(made, broadcast=True, hash=False)
            token = uuid.uuid4().hex[:8]
            h = scene.content_hash
            futures = [
                client.submit(
                    _task, h, shipped, spp, seed, a, b, threads, key=f"reflet-render-{h:016x}-{a}-{b}-{token}", pure=False
                )
                for a, b in ranges
            ]
            waiting: dict[int, _Done] = {}
            next_pass, passes_done, last_save = first_pass, first_pass, time.monotonic()
            for future in as_completed(futures):
                done: _Done = future.result()
                future.release()
                waiting[done.first] = done
                passes_done += done.end - done.first
                # The passes in pass order, as a local render adds them.
                while next_pass in waiting:
                    d = waiting.pop(next_pass)
                    for k in range(d.end - d.first):
                        sums += d.sums[k]
                    samples = _reflet.pass_range(spp, d.end - 1)[1]
                    invalid += d.invalid
                    first_invalid = first_invalid or d.first_invalid
                    report["rays"] += d.rays
                    report["passes"] += d.end - d.first
                    next_pass = d.end
                if callback is not None:
                    callback(passes_done, n_passes)
                if every is not None and checkpoint is not None and time.monotonic() - last_save >= every:
                    save()
                    last_save = time.monotonic()
                if limit is not None and time.monotonic() - start >= limit and next_pass < n_passes:
                    report["stopped"] = True
                    break
    except BaseException as e:
        report["cancelled"] = True
        client.cancel(futures)
        _finish(report, samples, invalid, first_invalid, start)
        save()
        if not isinstance(e, KeyboardInterrupt):
            raise
        image = _reflet.develop(sums, samples) if samples else None
        message = (
            f"render interrupted: the image holds {samples} of {spp} samples per pixel"
            if samples
            else "render interrupted before its first passes were merged: no image"
        )
        raise RenderInterrupted(message, image, {}, report) from None
    finally:
        if bar is not None:
            bar.close()
    client.cancel(futures)
    _finish(report, samples, invalid, first_invalid, start)
    save()
    return Film(sums, samples, spp, seed, report)


def _finish(report: dict, samples: int, invalid: int, first_invalid, start: float) -> None:
    report["samples_per_pixel"] = samples
    report["invalid_samples"] = invalid
    report["first_invalid_pixel"] = tuple(first_invalid) if first_invalid else None
    report["seconds"] = time.monotonic() - start


def render(scene, client=None, **options) -> np.ndarray:
    """Renders ``scene`` on a Dask cluster; returns the linear float32 (H, W, 3) image, the same bytes
    as ``scene.render()`` and ``reflet render`` give for the same scene, spp and seed.

    Takes :func:`render_film`'s options (``spp``, ``seed``, ``tasks``, ``threads``, ``time_limit``,
    ``checkpoint``, ``checkpoint_every``, ``resume``, ``progress``).
    """
    film = render_film(scene, client, **options)
    if film.samples == 0:
        raise RuntimeError("the render stopped before its first passes were merged: no image")
    return film.image()
