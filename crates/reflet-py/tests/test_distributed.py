"""reflet.distributed on a real Dask LocalCluster of two worker processes: the image is the local
render's and the CLI's byte for byte, whatever the tasks; a worker killed mid-task changes nothing; a
client interrupted resumes from its checkpoint (the CLI's format, both ways); a scene whose files exist
only on the client renders on the workers; a bundle that is not its hash's is refused."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import reflet
from conftest import SCENES, cli, small_copy

distributed = pytest.importorskip("distributed")
import reflet.distributed as rd  # noqa: E402
from reflet import _bundle  # noqa: E402

# 17 passes of 16 samples (a render of ≥ 128 spp takes passes of 16): room for 17 tasks.
SPP = 272


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def textured_scene(folder) -> "os.PathLike":
    """A mesh with an MTL file and its texture in a subfolder, and a sphere with an image texture."""
    mesh = folder / "mesh"
    mesh.mkdir(parents=True)
    checker = np.indices((8, 8)).sum(axis=0) % 2
    texels = np.stack([0.1 + 0.8 * checker, 0.3 + 0.0 * checker, 0.9 - 0.8 * checker], axis=2)
    reflet.write_image(mesh / "checker.png", texels)
    reflet.write_image(folder / "stripes.png", np.repeat(texels[:, :1], 8, axis=1))
    (mesh / "quad.mtl").write_text("newmtl tex\nKd 1 1 1\nmap_Kd checker.png\n")
    (mesh / "quad.obj").write_text(
        "mtllib quad.mtl\nv -2 -1 2\nv 2 -1 2\nv 2 -1 6\nv -2 -1 6\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl tex\nf 1/1 4/4 3/3 2/2\n"
    )
    path = folder / "textured.toml"
    path.write_text(
        """[render]
width = 40
height = 30
spp = 16
integrator = { type = "path", max_depth = 3 }
[camera]
position = [0, 0.5, -1]
look_at = [0, -0.5, 4]
fov_y = 50
[materials.striped]
type = "lambert"
reflectance = "stripes.png"
[[objects]]
shape = { type = "mesh", file = "mesh/quad.obj" }
[[objects]]
shape = { type = "sphere", center = [0.5, -0.3, 4], radius = 0.7 }
material = "striped"
[[lights]]
type = "point"
position = [0, 2, 1]
intensity = [20, 20, 20]
"""
    )
    return path


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    """Figure 1, the Cornell box and the textured mesh scene, small, with their local and CLI images."""
    out = {}
    for name, src, size in [
        ("fig1", SCENES / "seed/fig1-lambert.toml", (40, 30)),
        ("cornell", SCENES / "cornell.toml", (32, 32)),
        ("textured", None, None),
    ]:
        folder = tmp_path_factory.mktemp(name)
        path = textured_scene(folder) if src is None else small_copy(src, folder, *size, 16, name="scene.toml")
        cli("render", str(path), "-o", str(folder / "cli.exr"), "--quiet", "--spp", str(SPP), "--seed", "5")
        scene = reflet.load(path)
        local = scene.render(spp=SPP, seed=5)
        out[name] = (path, scene, local, (folder / "cli.exr").read_bytes())
    return out


def test_split_covers_the_passes_in_order():
    assert rd.split(0, 17, 3) == [(0, 6), (6, 12), (12, 17)]
    assert rd.split(4, 6, 5) == [(4, 5), (5, 6)]
    for first, end, tasks in [(0, 1, 1), (0, 64, 7), (3, 100, 17)]:
        r = rd.split(first, end, tasks)
        assert r[0][0] == first and r[-1][1] == end and all(a[1] == b[0] for a, b in zip(r, r[1:]))


@pytest.mark.parametrize("tasks", [1, 3, 17])
@pytest.mark.parametrize("name", ["fig1", "cornell", "textured"])
def test_the_image_is_the_local_renders_and_the_clis(client, scenes, tmp_path, name, tasks):
    path, scene, local, cli_exr = scenes[name]
    film = rd.render_film(scene, client, spp=SPP, seed=5, tasks=tasks)
    assert film.report["tasks"] == tasks and film.complete
    image = film.image()
    assert image.dtype == np.float32 and image.tobytes() == local.tobytes()
    reflet.write_image(tmp_path / "dist.exr", image)
    assert (tmp_path / "dist.exr").read_bytes() == cli_exr


def test_a_scene_whose_files_are_only_on_the_client(client, tmp_path):
    scene = reflet.load(textured_scene(tmp_path / "only-here"))
    local = scene.render(spp=32, seed=1)
    bundle = rd.bundle(scene)
    assert sorted(p for p, _ in bundle.files) == ["mesh/checker.png", "mesh/quad.mtl", "mesh/quad.obj", "stripes.png"]
    shutil.rmtree(tmp_path / "only-here")
    image = rd.render(scene, client, spp=32, seed=1, tasks=2, bundle=bundle)
    assert image.tobytes() == local.tobytes()


def test_bundle_paths_stay_inside_the_workers_folder(scenes):
    _, scene, _, _ = scenes["textured"]
    good = rd.bundle(scene)
    for bad in ["../escape.png", "/etc/passwd", "mesh/../../x.png", ""]:
        files = good.files + ((bad, b"x"),)
        forged = rd.Bundle(good.content_hash, good.name, good.description, files, _bundle._digest(
            good.content_hash, good.name, good.description, files))
        _bundle.forget()
        with pytest.raises(rd.BundleError, match="not a relative path inside"):
            _bundle.open_scene(forged, good.content_hash)
    _bundle.forget()
    assert _bundle.open_scene(good, good.content_hash).content_hash == good.content_hash
    _bundle.forget()


def test_a_bundle_that_is_not_its_hashs_is_refused(client, scenes):
    _, scene, _, _ = scenes["textured"]
    good = rd.bundle(scene)
    files = tuple((p, b"not a png" if p.endswith("stripes.png") else data) for p, data in good.files)
    forged = rd.Bundle(good.content_hash, good.name, good.description, files, good.digest)
    resealed = rd.Bundle(
        good.content_hash, good.name, good.description, files, _bundle._digest(good.content_hash, good.name, good.description, files)
    )
    other_key = rd.Bundle(good.content_hash ^ 1, good.name, good.description, good.files, good.digest)
    _bundle.forget()
    with pytest.raises(rd.BundleError, match="digest"):
        _bundle.open_scene(forged, good.content_hash)
    with pytest.raises(reflet.SceneError):
        _bundle.open_scene(resealed, good.content_hash)  # the forged PNG does not decode
    with pytest.raises(rd.BundleError, match="bundle is of scene"):
        _bundle.open_scene(other_key, good.content_hash)
    # On a worker too: the task fails with the same refusal, and no image is made.
    future = client.submit(rd._task, good.content_hash, forged, 16, 0, 0, 1, None, pure=False)
    with pytest.raises(rd.BundleError, match="digest"):
        future.result()
    with pytest.raises(ValueError, match="bundle: it is of scene"):
        rd.render_film(scene, client, spp=16, bundle=other_key)


def test_an_edited_texture_is_refused_by_the_content_hash(tmp_path):
    scene = reflet.load(textured_scene(tmp_path / "t"))
    bundle = rd.bundle(scene)
    reflet.write_image(tmp_path / "t" / "stripes.png", np.full((4, 4, 3), 0.5))
    edited = rd.bundle(reflet.load(tmp_path / "t" / "textured.toml"))
    swapped = rd.Bundle(bundle.content_hash, bundle.name, bundle.description, edited.files, "")
    swapped = rd.Bundle(*list(swapped.__dict__.values())[:4], _bundle._digest(*list(swapped.__dict__.values())[:4]))
    _bundle.forget()
    with pytest.raises(rd.BundleError, match="content hash"):
        _bundle.open_scene(swapped, bundle.content_hash)


def test_an_interrupted_client_resumes_from_its_checkpoint_and_the_cli_from_it(client, scenes, tmp_path):
    path, scene, local, cli_exr = scenes["cornell"]
    ck = tmp_path / "render.ck"

    def stop_halfway(done, total):
        if done >= total // 2:
            raise KeyboardInterrupt

    with pytest.raises(reflet.RenderInterrupted) as e:
        rd.render_film(scene, client, spp=SPP, seed=5, tasks=6, checkpoint=ck, checkpoint_every=0, progress=stop_halfway)
    held = e.value.samples_per_pixel
    assert 0 < held < SPP and e.value.image is not None and ck.exists()
    film = rd.render_film(scene, client, tasks=3, resume=ck, checkpoint=ck)
    assert film.samples == SPP and film.image().tobytes() == local.tobytes()
    # The CLI resumes the cluster's checkpoint of the half render.
    half = tmp_path / "half.ck"
    with pytest.raises(reflet.RenderInterrupted):
        rd.render_film(scene, client, spp=SPP, seed=5, tasks=6, checkpoint=half, checkpoint_every=0, progress=stop_halfway)
    cli("render", str(path), "-o", str(tmp_path / "resumed.exr"), "--quiet", "--resume", str(half))
    assert (tmp_path / "resumed.exr").read_bytes() == cli_exr


def test_a_time_limit_keeps_the_passes_merged(client, scenes):
    _, scene, _, _ = scenes["cornell"]
    film = rd.render_film(scene, client, spp=SPP, seed=5, tasks=17, time_limit=0)
    assert film.report["stopped"] and film.samples < SPP and film.samples % 16 == 0
    # The passes merged, added in order here from a one-process render of the same passes.
    passes = film.samples // 16
    if passes:
        sums = reflet._reflet.render_pass_films(scene._s, 0, passes, SPP, 5, None)[0]
        expected = np.zeros_like(film.sums)
        for p in sums:
            expected += p
        assert film.sums.tobytes() == expected.tobytes()


def test_a_cli_checkpoint_resumes_on_the_cluster(client, scenes, tmp_path):
    path, scene, local, _ = scenes["fig1"]
    ck = tmp_path / "cli.ck"
    # A time limit of 0 s stops the CLI after its first pass.
    cli("render", str(path), "-o", str(tmp_path / "first.exr"), "--quiet", "--spp", str(SPP), "--seed", "5",
        "--time-limit", "0s", "--checkpoint", str(ck))
    film = rd.render_film(scene, client, resume=ck, tasks=4)
    assert film.report["tasks"] == 4 and film.image().tobytes() == local.tobytes()


def test_python_m_reflet_render(client, scenes, tmp_path):
    path, scene, _, _ = scenes["fig1"]
    cli("render", str(path), "-o", str(tmp_path / "cli.png"), "--quiet", "--spp", "64", "--seed", "2")
    address = client.scheduler.address
    run = subprocess.run(
        [sys.executable, "-m", "reflet", "render", str(path), "-o", str(tmp_path / "dist.png"), "--spp", "64",
         "--seed", "2", "--tasks", "5", "--scheduler", address],
        capture_output=True, text=True,
    )
    assert run.returncode == 0, run.stderr
    assert "64 spp" in run.stderr and "5 tasks" in run.stderr
    assert (tmp_path / "dist.png").read_bytes() == (tmp_path / "cli.png").read_bytes()
    bad = subprocess.run([sys.executable, "-m", "reflet", "render", str(path), "-o", str(tmp_path / "x.tiff")],
                         capture_output=True, text=True)
    assert bad.returncode == 1 and "unknown image format" in bad.stderr


def test_python_m_reflet_render_starts_a_local_cluster(scenes, tmp_path):
    path, scene, _, _ = scenes["cornell"]
    cli("render", str(path), "-o", str(tmp_path / "cli.exr"), "--quiet", "--spp", "32", "--seed", "4")
    run = subprocess.run(
        [sys.executable, "-m", "reflet", "render", str(path), "-o", str(tmp_path / "dist.exr"), "--spp", "32",
         "--seed", "4", "--workers", "1", "--quiet"],
        capture_output=True, text=True,
    )
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "dist.exr").read_bytes() == (tmp_path / "cli.exr").read_bytes()


def test_ctrl_c_writes_the_passes_merged_and_the_checkpoint_resumes(client, tmp_path):
    path = small_copy(SCENES / "cornell.toml", tmp_path, 48, 48, 16)
    ck, out = tmp_path / "render.ck", tmp_path / "out.exr"
    command = [sys.executable, "-m", "reflet", "render", str(path), "-o", str(out), "--spp", "512", "--tasks", "32",
               "--checkpoint", str(ck), "--checkpoint-every", "0s", "--scheduler", client.scheduler.address]
    run = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not ck.exists() and time.monotonic() < deadline and run.poll() is None:
        time.sleep(0.05)
    run.send_signal(signal.SIGINT)
    _, err = run.communicate(timeout=60)
    assert run.returncode == 130, err
    assert out.exists() and "of 512 spp: resume with --resume" in err
    cli("render", str(path), "-o", str(tmp_path / "resumed.exr"), "--quiet", "--resume", str(ck))
    cli("render", str(path), "-o", str(tmp_path / "whole.exr"), "--quiet", "--spp", "512")
    assert (tmp_path / "resumed.exr").read_bytes() == (tmp_path / "whole.exr").read_bytes()


def test_a_worker_killed_mid_task_loses_only_its_task(client, tmp_path):
    """Last: it leaves the cluster with a restarted worker."""
    path = small_copy(SCENES / "cornell.toml", tmp_path, 80, 80, 16)
    scene = reflet.load(path)
    local = scene.render(spp=SPP, seed=5, threads=2)
    pids = client.run(os.getpid)
    killed = []

    import threading

    def killer():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            for worker, keys in client.processing().items():
                if keys and worker in pids:
                    time.sleep(0.2)  # well inside the task (each is ~1 s)
                    os.kill(pids[worker], signal.SIGKILL)
                    killed.append(worker)
                    return
            time.sleep(0.02)

    t = threading.Thread(target=killer)
    t.start()
    film = rd.render_film(scene, client, spp=SPP, seed=5, tasks=4)
    t.join()
    assert killed, "no task was seen running"
    assert film.image().tobytes() == local.tobytes()
    client.wait_for_workers(2, timeout=60)
