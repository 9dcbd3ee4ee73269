"""Rendering: the CLI's bytes, numpy's own arrays, determinism, the GIL released, Ctrl-C, progress."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

import reflet
from conftest import SCENES, cli, small_copy


@pytest.fixture(scope="module")
def small_cornell(tmp_path_factory):
    return small_copy(SCENES / "cornell.toml", tmp_path_factory.mktemp("cornell"), 96, 72, 16)


@pytest.mark.parametrize("name", ["cornell.toml", "seed/fig1-lambert.toml", "seed/fig4c-cook-torrance-metal1.toml"])
def test_render_bytes_equal_the_clis(tmp_path, name):
    src = small_copy(SCENES / name, tmp_path, 80, 60, 8, name="scene.toml")
    cli("render", str(src), "-o", str(tmp_path / "cli.exr"), "--quiet", "--seed", "3")
    cli("render", str(src), "-o", str(tmp_path / "cli.png"), "--quiet", "--seed", "3")
    scene = reflet.load(src)
    image = scene.render(seed=3)
    reflet.write_image(tmp_path / "py.exr", image)
    reflet.write_image(tmp_path / "py.png", image, display=scene.display)
    assert (tmp_path / "py.exr").read_bytes() == (tmp_path / "cli.exr").read_bytes()
    assert (tmp_path / "py.png").read_bytes() == (tmp_path / "cli.png").read_bytes()


def test_images_are_numpys_own_float32_arrays(small_cornell):
    image = reflet.load(small_cornell).render()
    assert image.dtype == np.float32 and image.shape == (72, 96, 3)
    assert image.flags.owndata and image.base is None and image.flags.c_contiguous and image.flags.writeable
    assert np.isfinite(image).all() and image.max() > 0


def test_the_image_does_not_depend_on_threads(small_cornell):
    scene = reflet.load(small_cornell)
    one = scene.render(threads=1)
    assert np.array_equal(one, scene.render(threads=2))
    assert np.array_equal(one, scene.render(threads=3))
    assert not np.array_equal(one, scene.render(seed=1))


def test_overrides_are_for_one_render(small_cornell):
    scene = reflet.load(small_cornell)
    scene.render(spp=2)
    assert scene.last_report["samples_per_pixel"] == 2
    assert scene.spp == 16 and scene.seed == 0
    with pytest.raises(reflet.SceneError, match=r"render.spp: spp = 0 is out of range"):
        scene.render(spp=0)
    with pytest.raises(OverflowError):
        scene.render(spp=-1)
    with pytest.raises(ValueError, match="threads"):
        scene.render(threads=0)
    with pytest.raises(ValueError, match="unknown AOV"):
        scene.render(aovs=["albdo"])


def test_aovs_come_with_the_image(small_cornell, tmp_path):
    scene = reflet.load(small_cornell)
    out = scene.render(aovs=["albedo", "normal", "depth"])
    assert set(out) == {"image", "albedo", "normal", "depth"}
    assert np.array_equal(out["image"], scene.render())
    cli("render", str(small_cornell), "-o", str(tmp_path / "cli.exr"), "--quiet", "--aov", "albedo,normal,depth")
    for aov in ["albedo", "normal", "depth"]:
        reflet.write_image(tmp_path / f"py.{aov}.exr", out[aov])
        assert (tmp_path / f"py.{aov}.exr").read_bytes() == (tmp_path / f"cli.{aov}.exr").read_bytes(), aov


def test_progress_callable_sees_every_pass(small_cornell):
    seen = []
    reflet.load(small_cornell).render(spp=16, progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (8, 8)
    assert all(a[0] <= b[0] for a, b in zip(seen, seen[1:]))
    assert all(total == 8 for _, total in seen)


def test_progress_bar_and_an_exception_from_the_callable(small_cornell, capsys):
    scene = reflet.load(small_cornell)
    scene.render(progress=True)

    def stop(done, total):
        if done >= 1:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        scene.render(spp=1024, progress=stop)
    assert scene.last_image is not None
    assert 1 <= scene.last_report["samples_per_pixel"] < 1024


def test_time_limit_keeps_whole_passes(small_cornell):
    scene = reflet.load(small_cornell)
    start = time.monotonic()
    image = scene.render(spp=1 << 20, time_limit=0.3)
    assert time.monotonic() - start < 5
    r = scene.last_report
    assert r["stopped"] and 0 < r["samples_per_pixel"] < 1 << 20
    assert np.array_equal(image, scene.last_image)


def test_the_gil_is_released_while_rendering(small_cornell):
    scene = reflet.load(small_cornell)
    ticks = 0
    stop = threading.Event()

    def count():
        nonlocal ticks
        while not stop.is_set():
            ticks += 1

    t = threading.Thread(target=count)
    t.start()
    try:
        before = ticks
        scene.render(spp=256)
        during = ticks - before
    finally:
        stop.set()
        t.join()
    assert during > 10_000, during


def test_ctrl_c_stops_within_a_second_and_keeps_the_passes_done(small_cornell):
    scene = reflet.load(small_cornell)
    sent = []

    def interrupt():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(0.5, interrupt)
    timer.start()
    with pytest.raises(KeyboardInterrupt) as info:
        scene.render(spp=1 << 20)
    stopped = time.monotonic()
    timer.join()
    assert stopped - sent[0] < 1.0, stopped - sent[0]
    e = info.value
    assert isinstance(e, reflet.RenderInterrupted)
    assert e.image is not None and e.image.shape == (72, 96, 3) and e.image.flags.owndata
    assert 0 < e.samples_per_pixel < 1 << 20
    assert np.array_equal(scene.last_image, e.image)
    # Whole passes of 16 samples; from 128 samples on, an uninterrupted render of that many takes the
    # same passes, so it is the same image, bit for bit.
    assert e.samples_per_pixel % 16 == 0
    if e.samples_per_pixel >= 128:
        assert np.array_equal(scene.render(spp=e.samples_per_pixel), e.image)
