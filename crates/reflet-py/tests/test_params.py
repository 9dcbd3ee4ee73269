"""Parameters: stable keys, validated updates that rebuild only what changed, sweeps."""

from __future__ import annotations

import numpy as np
import pytest

import reflet
from conftest import SCENES, small_copy


@pytest.fixture
def fig4(tmp_path):
    """The seed's Figure 4c (a Cook-Torrance sphere on a plane, direct lighting), small."""
    return small_copy(SCENES / "seed/fig4c-cook-torrance-metal1.toml", tmp_path, 90, 60, 4)


def test_keys_name_the_files_fields():
    params = reflet.load(SCENES / "cornell.toml").parameters()
    for key in ["materials.gold.roughness", "lights[0].radiance", "camera.position", "render.spp"]:
        assert key in params, key
    assert params["render.spp"] == 64
    assert params["camera.position"] == [0, 1, 3.4]
    assert params.changed() == []


def test_a_roughness_changes_exactly_the_spheres_pixels_and_matches_a_fresh_load(fig4, tmp_path):
    scene = reflet.load(fig4)
    before = scene.render(aovs=["depth"])
    params = scene.parameters()
    params["materials.sphere.roughness"] = 0.6
    assert params.changed() == ["materials.sphere.roughness"]
    assert params.update() == ["materials.sphere"]
    after = scene.render()
    # The pixels that see the sphere: nearer than the plane (the sphere is removed to find them).
    d = scene.to_dict()
    d["objects"] = [o for o in d["objects"] if o["shape"]["type"] != "sphere"]
    plane_depth = reflet.load_dict(d, base_dir=tmp_path).render(aovs=["depth"])["depth"][..., 0]
    sphere = before["depth"][..., 0] != plane_depth
    changed = (after != before["image"]).any(axis=2)
    assert changed.any() and not (changed & ~sphere).any(), "pixels off the sphere changed"
    assert changed.sum() > 0.5 * sphere.sum()
    edited = tmp_path / "edited.toml"
    edited.write_text(fig4.read_text().replace("roughness = 0.3", "roughness = 0.6", 1))
    assert np.array_equal(after, reflet.load(edited).render())
    assert scene.content_hash == reflet.load(edited).content_hash


def test_a_sweep_is_a_four_line_loop(fig4):
    scene = reflet.load(fig4)
    params, images = scene.parameters(), []
    for r in np.linspace(0, 1, 11):
        params["materials.sphere.roughness"] = r
        params.update()
        images.append(scene.render())
    assert len(images) == 11
    assert all(not np.array_equal(a, b) for a, b in zip(images, images[1:]))
    assert scene["materials.sphere.roughness"] == 1


def test_scene_items_and_what_is_rebuilt(fig4):
    scene = reflet.load(fig4)
    scene["camera.fov_y"] = 40
    assert scene["camera.fov_y"] == 40
    assert scene.update({"render.seed": 4, "render.spp": 2}) == ["settings"]
    assert scene.spp == 2 and scene.seed == 4
    assert scene.update({"lights[0].intensity": [30, 30, 30]}) == ["scene"]
    assert scene.update({"lights[0].intensity": [30, 30, 30]}) == []
    assert scene.update({"render.integrator": "path"}) == ["integrator"]
    image = scene.render()
    assert np.isfinite(image).all()


def test_values_are_validated_as_the_files_and_nothing_changes_on_an_error(fig4, tmp_path):
    scene = reflet.load(fig4)
    image = scene.render()
    bad = tmp_path / "bad.toml"
    bad.write_text(fig4.read_text().replace("roughness = 0.3", "roughness = 1.5", 1))
    with pytest.raises(reflet.SceneError) as from_file:
        reflet.load(bad)
    params = scene.parameters()
    params["render.seed"] = 9
    params["materials.sphere.roughness"] = 1.5
    with pytest.raises(reflet.SceneError) as from_param:
        params.update()
    assert from_param.value.reason == from_file.value.reason
    assert from_param.value.help == from_file.value.help
    assert str(from_param.value).startswith(f"{fig4}: materials.sphere.roughness: 1.5 is not in [0, 1]")
    assert scene.seed == 0 and np.array_equal(scene.render(), image)
    with pytest.raises(reflet.SceneError, match="did you mean `roughness`"):
        scene["materials.sphere.rougness"] = 0.2
    with pytest.raises(reflet.SceneError, match="texture smooth: the file does not exist"):
        scene["materials.sphere.roughness"] = "smooth"
    with pytest.raises(reflet.SceneError, match='render.spp: invalid type: string "many"'):
        scene["render.spp"] = "many"
    with pytest.raises(reflet.SceneError, match="no such parameter"):
        scene["materials.spear.roughness"] = 0.2
    with pytest.raises(ValueError, match="not finite"):
        scene["materials.sphere.roughness"] = float("nan")
    with pytest.raises(KeyError):
        scene.parameters()["no.such.key"]
    with pytest.raises(TypeError):
        scene.update([("render.spp", 4)])


def test_numpy_values_are_accepted(fig4):
    scene = reflet.load(fig4)
    scene["camera.position"] = np.array([0.0, 0.2, 0.0], dtype=np.float32)
    scene["materials.sphere.roughness"] = np.float64(0.25)
    scene["render.spp"] = np.int64(2)
    assert scene["camera.position"] == pytest.approx([0, 0.2, 0])
    assert scene["materials.sphere.roughness"] == 0.25 and scene.spp == 2


def test_the_metalness_series_is_the_seeds_figure_4(tmp_path):
    scene = reflet.load(small_copy(SCENES / "seed/fig4a-cook-torrance-metal0.toml", tmp_path, 60, 40, 2))
    for metalness, name in [(0.5, "fig4b-cook-torrance-metal0.5.toml"), (1, "fig4c-cook-torrance-metal1.toml")]:
        assert scene.update({"materials.sphere.metalness": metalness}) == ["materials.sphere"]
        other = reflet.load(small_copy(SCENES / "seed" / name, tmp_path, 60, 40, 2))
        assert np.array_equal(scene.render(), other.render()), name
