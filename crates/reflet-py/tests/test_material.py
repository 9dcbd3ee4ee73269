"""The BRDF laboratory in numpy: values equal the library's (the CLI's numbers), arrays checked."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import reflet
from conftest import SCENES, cli

CT = 'type = "cook-torrance", roughness = 0.3, metalness = 1'


def hemisphere(n, seed=0, dtype=np.float32):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2])
    return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(dtype)


def test_lambert_is_rho_over_pi():
    m = reflet.Material(type="lambert", reflectance=[0.2, 0.5, 0.8])
    wo, wi = hemisphere(1000, 1), hemisphere(1000, 2)
    f = m.eval(wo, wi)
    assert f.dtype == np.float32 and f.shape == (1000, 3)
    assert np.allclose(f, np.float32([0.2, 0.5, 0.8]) / np.float32(math.pi), rtol=1e-6)
    below = wi * np.float32([1, 1, -1])
    assert (m.eval(wo, below) == 0).all() and (m.pdf(wo, below) == 0).all()
    assert np.allclose(m.pdf(wo, wi), wi[:, 2] / math.pi, rtol=1e-6)


def test_cook_torrance_at_normal_incidence_is_d_f0_over_four():
    # h = n: D = 1/(π α²), G = 1, F = F0, f = D F0 / 4 (metalness 1: no diffuse part).
    m = reflet.Material(type="cook-torrance", roughness=0.3, metalness=1, specular=[1, 0.85, 0.57], multiscatter=False)
    f = m.eval([0, 0, 1], [0, 0, 1])
    alpha = 0.3**2
    assert np.allclose(f, np.array([1, 0.85, 0.57]) / (math.pi * alpha**2) / 4, rtol=1e-5)


def test_eval_equals_the_clis_lobe_numbers():
    out = cli("brdf", "plot", "-m", CT, "--theta-i", "30", "--steps", "90", "--json")
    data = json.loads(out.stdout)
    t_o = np.radians(np.array(data["theta_o_deg"], dtype=np.float32))
    t_i = np.radians(np.float32(30))
    wo = np.stack([np.sin(t_o), np.zeros_like(t_o), np.cos(t_o)], axis=1)
    wi = np.array([-np.sin(t_i), 0, np.cos(t_i)], dtype=np.float32)
    f = reflet.Material.from_toml(CT).eval(wo, wi)
    expected = np.array(data["materials"][0]["f"], dtype=np.float32)
    # numpy's and Rust's float32 sine may differ in the last bit: away from grazing angles, that moves
    # f by far less than 1e-4.
    inside = np.abs(np.array(data["theta_o_deg"])) <= 80
    assert inside.sum() > 70
    assert np.allclose(f[inside], expected[inside], rtol=1e-4, atol=1e-6)


def test_albedo_and_check_are_the_clis_numbers():
    m = reflet.Material.from_toml(CT)
    out = json.loads(cli("brdf", "albedo", "-m", CT, "--samples", "2000", "--step", "30", "--json").stdout)
    theta = out["theta_o_deg"]
    mean, err = m.albedo(theta, samples=2000, seed=1)
    series = out["materials"][0]
    assert np.array_equal(mean, np.array([a["mean"] for a in series["albedo"]], dtype=np.float32))
    assert np.array_equal(err, np.array([a["std_error"] for a in series["albedo"]], dtype=np.float32))
    wmean, _ = m.white().albedo(theta, samples=2000, seed=1)
    assert np.array_equal(wmean, np.array([a["mean"] for a in series["furnace"]], dtype=np.float32))
    assert m.albedo(45.0, samples=2000)[0].shape == (3,)
    assert series["label"] == m.label and series["energy"] == m.energy
    checked = cli("brdf", "check", "-m", CT, "--samples", "2000", "--json", check=False)
    assert m.check(samples=2000) == json.loads(checked.stdout)
    kw = reflet.Material(type="cook-torrance", roughness=0.3, metalness=1)
    assert kw.label == m.label and kw.check(samples=2000) == m.check(samples=2000)


def test_sample_agrees_with_eval_and_pdf():
    m = reflet.Material.from_toml('type = "conductor", metal = "gold", roughness = 0.4')
    wo = hemisphere(20000, 3)
    wi, weight, pdf = m.sample(wo, seed=5)
    ok = pdf > 0
    assert ok.mean() > 0.9
    assert np.allclose(pdf[ok], m.pdf(wo[ok], wi[ok]), rtol=1e-4)
    f = m.eval(wo[ok], wi[ok])
    assert np.allclose(weight[ok], f * (wi[ok, 2:3] / pdf[ok, None]), rtol=1e-4)
    assert (wi[~ok] == 0).all() and (weight[~ok] == 0).all()
    u = np.random.default_rng(0).random((100, 3), dtype=np.float32)
    a = m.sample(wo[:100], u)
    assert all(np.array_equal(x, y) for x, y in zip(a, m.sample(wo[:100].astype(np.float64), u.astype(np.float64))))


def test_any_float_dtype_and_layout_gives_the_same_values():
    m = reflet.Material(type="metal-rough", base_color=[0.8, 0.2, 0.1], metallic=0.5, roughness=0.4)
    wo, wi = hemisphere(500, 4), hemisphere(500, 5)
    f = m.eval(wo, wi)
    assert np.array_equal(m.eval(wo.astype(np.float64), wi.astype(np.float64)), f)
    assert np.array_equal(m.eval(np.asfortranarray(wo), wi), f)
    wide = np.zeros((500, 6), dtype=np.float32)
    wide[:, ::2] = wo
    assert np.array_equal(m.eval(wide[:, ::2], wi), f)
    assert np.array_equal(m.eval(wo[::-1], wi[::-1]), f[::-1])
    h = np.array([[0, 0, 1], [0.6, 0, 0.8]], dtype=np.float16)
    assert np.array_equal(m.eval(h, h), m.eval(h.astype(np.float32), h.astype(np.float32)))
    assert np.array_equal(m.eval(wo[0], wi)[3], m.eval(wo[0], wi[3]))
    assert m.eval(wo.reshape(20, 25, 3), wi.reshape(20, 25, 3)).shape == (20, 25, 3)
    assert m.eval(wo[:0], wi[:0]).shape == (0, 3)
    assert m.eval(wo[0].tolist(), wi[0].tolist()).shape == (3,)


def test_bad_arrays_are_refused_clearly():
    m = reflet.Material(type="lambert")
    wo = hemisphere(10)
    with pytest.raises(TypeError, match="dtype int64"):
        m.eval(np.zeros((10, 3), dtype=np.int64), wo)
    with pytest.raises(TypeError, match="dtype complex"):
        m.eval(wo.astype(np.complex64), wo)
    with pytest.raises(TypeError):
        m.eval("up", wo)
    with pytest.raises(ValueError, match=r"shape \(10, 2\)"):
        m.eval(wo[:, :2], wo)
    with pytest.raises(ValueError, match="same shape"):
        m.eval(wo, hemisphere(7))
    with pytest.raises(ValueError, match=r"wi\[0\] .* has length"):
        m.eval(wo, wo * 2)
    nan = wo.copy()
    nan[4, 1] = np.nan
    with pytest.raises(ValueError, match=r"wo\[4\]"):
        m.pdf(nan, wo)
    with pytest.raises(ValueError, match=r"not in \[0, 1\)"):
        m.sample(wo, np.ones((10, 3)))
    with pytest.raises(ValueError, match="theta_o"):
        m.albedo(120)


def test_the_first_bad_direction_is_named_in_large_arrays():
    # The unit-length check runs inside the parallel evaluation, chunk by chunk: the error must still
    # name the first bad direction of the whole array, wo's before wi's, in either dtype.
    m = reflet.Material(type="lambert")
    wo, wi = hemisphere(30000, 6), hemisphere(30000, 7)
    for dtype in (np.float32, np.float64):
        a, b = wo.astype(dtype), wi.astype(dtype)
        a[20000] *= 1.5
        a[9000, 2] = np.inf
        b[100] = np.nan
        b[7000] *= 0.5
        with pytest.raises(ValueError, match=r"^wo\[9000\] = \(.*, inf\) has length inf"):
            m.eval(a, b)
        with pytest.raises(ValueError, match=r"^wo\[9000\]"):
            m.pdf(a, b)
        with pytest.raises(ValueError, match=r"^wi\[100\] = \(NaN, NaN, NaN\) has length NaN"):
            m.eval(wo.astype(dtype), b)
        with pytest.raises(ValueError, match=r"^wo\[9000\]"):
            m.sample(a)
        u = np.random.default_rng(1).random((30000, 3)).astype(dtype)
        u[12345, 1] = 1.0
        u[23456, 0] = -0.25
        with pytest.raises(ValueError, match=r"^u\[12345\] = 1 is not in \[0, 1\)"):
            m.sample(wo, u)


def test_out_receives_the_values_and_is_returned():
    m = reflet.Material(type="conductor", metal="gold", roughness=0.3)
    wo, wi = hemisphere(9000, 8), hemisphere(9000, 9)
    f, p = m.eval(wo, wi), m.pdf(wo, wi)
    out = np.full((9000, 3), np.nan, dtype=np.float32)
    assert m.eval(wo, wi, out=out) is out and np.array_equal(out, f)
    below = wi * np.float32([1, 1, -1])
    assert m.eval(wo, below, out) is out and (out == 0).all(), "values not written stay zero, not stale"
    pout = np.empty(9000, dtype=np.float32)
    assert m.pdf(wo, wi, out=pout) is pout and np.array_equal(pout, p)
    with pytest.raises(TypeError, match="float32 numpy array of shape \\[9000, 3\\], not an array of dtype float64"):
        m.eval(wo, wi, out=np.empty((9000, 3)))
    with pytest.raises(TypeError, match="not list"):
        m.eval(wo, wi, out=[0.0] * 3)
    with pytest.raises(ValueError, match=r"out has shape \[9000\]"):
        m.eval(wo, wi, out=pout)
    with pytest.raises(ValueError, match="C-contiguous"):
        m.eval(wo, wi, out=np.empty((3, 9000), dtype=np.float32).T)
    frozen = np.empty((9000, 3), dtype=np.float32)
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="out"):
        m.eval(wo, wi, out=frozen)


def test_a_chunk_with_a_refused_pair_still_names_it_and_the_others_are_evaluated():
    # The checks run before the evaluations, chunk by chunk: a refused pair in the middle of a chunk
    # must not shift the values of the pairs around it.
    m = reflet.Material(type="cook-torrance", roughness=0.3, metalness=0.5)
    wo, wi = hemisphere(5000, 10), hemisphere(5000, 11)
    f = m.eval(wo, wi)
    assert np.array_equal(m.eval(wo[:4000], wi[:4000]), f[:4000])
    assert np.array_equal(m.eval(wo[1000:], wi[1000:]), f[1000:])
    assert np.array_equal(m.eval(wo.astype(np.float64), wi.astype(np.float64)), f)
    bad = wo.copy()
    bad[2500] *= 3
    with pytest.raises(ValueError, match=r"^wo\[2500\]"):
        m.eval(bad, wi)


def test_material_errors_are_the_scene_loaders():
    with pytest.raises(reflet.SceneError, match=r"material.roughness: 1.5 is not in \[0, 1\]"):
        reflet.Material(type="cook-torrance", roughness=1.5)
    with pytest.raises(reflet.SceneError) as info:
        reflet.Material.from_toml('type = "cook-torrance", roughness = 1.5', name="--material")
    printed = cli("brdf", "check", "-m", 'type = "cook-torrance", roughness = 1.5', check=False).stderr
    assert str(info.value) in printed, (str(info.value), printed)
    assert (info.value.line, info.value.column) == (1, 37)
    with pytest.raises(reflet.SceneError, match="did you mean `lambert`"):
        reflet.Material(type="lamber")
    with pytest.raises(reflet.SceneError, match="unknown field `rougness`"):
        reflet.Material(type="lambert", rougness=0.2)


def test_scene_materials():
    scene = reflet.load(SCENES / "cornell.toml")
    gold = scene.materials["gold"]
    assert gold.label == "gold" and gold.model == "conductor"
    same = reflet.Material(type="conductor", metal="gold", roughness=scene["materials.gold.roughness"], multiscatter=False)
    wo, wi = hemisphere(100, 8), hemisphere(100, 9)
    assert np.array_equal(gold.eval(wo, wi), same.eval(wo, wi))
    assert set(scene.materials) == {"white", "red", "green", "gold"}
    with pytest.raises(KeyError, match="did you mean `gold`"):
        scene.materials["golld"]
    checker = reflet.load(SCENES / "checker.toml")
    with pytest.raises(reflet.SceneError, match="textures"):
        checker.materials["floor"]
