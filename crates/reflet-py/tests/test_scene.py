"""Scenes: loading every format, round trips through dicts and files, errors located like the CLI's."""

from __future__ import annotations

import json

import pytest

import reflet
from conftest import REPO, SCENES, cli


def test_load_toml_and_json_give_the_same_scene(tmp_path):
    scene = reflet.load(SCENES / "cornell.toml")
    (tmp_path / "cornell.json").write_text(json.dumps(scene.to_dict()))
    again = reflet.load(tmp_path / "cornell.json")
    assert again.to_dict() == scene.to_dict()
    assert again.content_hash == scene.content_hash
    assert scene.size == (400, 400) and scene.spp == 64
    assert repr(scene).startswith("<reflet.Scene")


def test_dict_and_file_round_trips(tmp_path):
    for name in ["cornell.toml", "checker.toml", "seed/fig4c-cook-torrance-metal1.toml"]:
        scene = reflet.load(SCENES / name)
        d = scene.to_dict()
        assert reflet.load_dict(d).to_dict() == d
        for ext in ["toml", "json"]:
            scene.save(tmp_path / f"saved.{ext}")
            assert reflet.load(tmp_path / f"saved.{ext}").to_dict() == d, (name, ext)
        text = (SCENES / name).read_text()
        assert reflet.loads(text).to_dict() == d
        assert reflet.loads(json.dumps(d), format="json").to_dict() == d


def test_the_same_content_hash_as_the_library_gives_after_a_round_trip():
    a = reflet.load(SCENES / "cornell.toml")
    b = reflet.load_dict(a.to_dict())
    assert a.content_hash == b.content_hash


def test_a_bad_file_raises_the_clis_located_error(tmp_path):
    text = (SCENES / "cornell.toml").read_text().replace("roughness = 0.4", "roughness = 1.5", 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(reflet.SceneError) as info:
        reflet.load(bad)
    e = info.value
    printed = cli("check", str(bad), check=False).stderr.strip()
    assert str(e) in printed, (str(e), printed)
    assert e.path == str(bad)
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "roughness = 1.5" in l)
    assert (e.line, e.column) == (line, text.splitlines()[line - 1].index("1.5") + 1)
    assert "materials.gold.roughness" in e.reason and "not in [0, 1]" in e.reason
    assert e.help and "roughness" in e.help
    assert isinstance(e, ValueError)


def test_syntax_errors_and_typos_are_located(tmp_path):
    bad = tmp_path / "typo.toml"
    bad.write_text('[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n[materials.m]\ntype = "lamber"\n')
    with pytest.raises(reflet.SceneError) as info:
        reflet.load(bad)
    assert (info.value.line, info.value.column) == (5, 8)
    assert "did you mean `lambert`?" in info.value.help
    assert str(info.value) in cli("check", str(bad), check=False).stderr
    with pytest.raises(reflet.SceneError) as info:
        reflet.loads("[camera\n", name="inline")
    assert info.value.path == "inline" and info.value.line == 1
    with pytest.raises(reflet.SceneError) as info:
        reflet.load(tmp_path / "missing.toml")
    assert "cannot read the scene file" in str(info.value)


def test_dict_errors_name_the_key():
    d = reflet.load(SCENES / "cornell.toml").to_dict()
    d["render"]["spp"] = "many"
    with pytest.raises(reflet.SceneError) as info:
        reflet.load_dict(d)
    assert str(info.value).startswith("<dict>: render.spp: invalid type: string")
    d["render"]["spp"] = 16
    d["materials"]["gold"]["roughness"] = float("nan")
    with pytest.raises(ValueError, match="materials.gold.roughness"):
        reflet.load_dict(d)
    d["materials"]["gold"]["roughness"] = 2
    with pytest.raises(reflet.SceneError, match=r"materials.gold.roughness: 2 is not in \[0, 1\]"):
        reflet.load_dict(d)


def test_save_never_overwrites_the_file_read(tmp_path):
    src = tmp_path / "scene.toml"
    src.write_text((SCENES / "cornell.toml").read_text())
    scene = reflet.load(src)
    before = src.read_bytes()
    with pytest.raises(reflet.SceneError, match="does not overwrite"):
        scene.save(src)
    assert src.read_bytes() == before
    with pytest.raises(reflet.SceneError, match="unknown scene format"):
        scene.save(tmp_path / "scene.yaml")
    assert not list(tmp_path.glob("*.tmp")) and not list(tmp_path.glob(".*.tmp"))


def test_meshes_are_found_beside_the_file():
    if not (REPO.parent / "shared" / "data" / "Bunny.obj").exists():
        pytest.skip("the bunny lives in ../shared/data (beside the checkout, as in CI)")
    # The bunny lives outside the scene's folder: refused unless allowed, as on the command line.
    with pytest.raises(reflet.SceneError, match="outside the scene's folder"):
        reflet.load(SCENES / "bunny.toml")
    scene = reflet.load(SCENES / "bunny.toml", allow_outside=True)
    assert "bunny" in scene.materials
    again = reflet.loads((SCENES / "bunny.toml").read_text(), base_dir=SCENES, allow_outside=True)
    assert again.content_hash == scene.content_hash
