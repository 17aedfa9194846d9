"""Scenes from files, dicts and text; the error classes."""
import json

import numpy as np
import pytest

import sphfsi


def floating_dict(scenes_dir):
    return json.loads((scenes_dir / "floating_box.json").read_text())


def test_error_classes_are_one_hierarchy_and_the_builtins():
    assert issubclass(sphfsi.InputError, sphfsi.Error) and issubclass(sphfsi.InputError, ValueError)
    assert issubclass(sphfsi.StateError, sphfsi.Error) and issubclass(sphfsi.StateError, RuntimeError)
    assert issubclass(sphfsi.IoError, sphfsi.Error) and issubclass(sphfsi.IoError, OSError)
    assert issubclass(sphfsi.Error, Exception)


def test_misspelt_key_in_a_dict_names_the_key(scenes_dir):
    d = floating_dict(scenes_dir)
    d["solver"]["spacng"] = d["solver"].pop("spacing")
    with pytest.raises(sphfsi.InputError) as e:
        sphfsi.scene_from_dict(d)
    assert 'solver.spacng is not a known key (did you mean "spacing"?)' in str(e.value)


def test_misspelt_key_in_a_body(scenes_dir):
    d = floating_dict(scenes_dir)
    d["bodies"][0]["desnity"] = 3
    with pytest.raises(ValueError, match=r'bodies\[0\]\.desnity is not a known key \(did you mean "density"\?\)'):
        sphfsi.scene_from_dict(d)


def test_dict_file_and_text_give_the_same_scene(scenes_dir):
    path = scenes_dir / "floating_box.json"
    from_file = sphfsi.load_scene(str(path)).to_dict()
    assert sphfsi.scene_from_dict(floating_dict(scenes_dir)).to_dict() == from_file
    assert sphfsi.parse_scene(path.read_text()).to_dict() == from_file
    # The resolved scene reads back as itself (every key present).
    assert sphfsi.scene_from_dict(from_file).to_dict() == from_file


def test_numpy_values_in_a_dict(scenes_dir):
    d = floating_dict(scenes_dir)
    d["bodies"][0]["position"] = np.array([0.15, 0.015, 0.16])
    d["bodies"][0]["density"] = np.float64(600.0)
    b = sphfsi.scene_from_dict(d).to_dict()["bodies"][0]
    assert b["position"] == [0.15, 0.015, 0.16] and b["density"] == 600.0


def test_bad_values_and_files_are_input_errors(scenes_dir, tmp_path):
    d = floating_dict(scenes_dir)
    d["bodies"][0]["density"] = -3
    with pytest.raises(sphfsi.InputError, match=r"bodies\[0\]\.density must be > 0"):
        sphfsi.scene_from_dict(d)
    with pytest.raises(sphfsi.InputError, match="cannot read the scene file"):
        sphfsi.load_scene(str(tmp_path / "missing.json"))
    with pytest.raises(sphfsi.InputError, match=r"my.json:1:\d+"):
        sphfsi.parse_scene('{"solver": ', "my.json")
    with pytest.raises(sphfsi.InputError, match="must be a number, string"):
        sphfsi.scene_from_dict({"description": object()})


def test_scene_settings_and_build_world(scenes_dir):
    scene = sphfsi.load_scene(str(scenes_dir / "floating_box.json"))
    assert scene.body_names == ["box"]
    assert scene.end_time == 3.0 and scene.solver.dx == 0.005 and scene.fluid.c0 == 12.1
    scene.threads = 1
    assert scene.solver.threads == 1
    world = sphfsi.build_world(scene)
    box = world.find_body("box")
    assert box and world.name(box) == "box" and world.bodies == [box]
    assert world.find_body("crate") is None
    assert world.find_probe("surface") == world.probes[0]
    assert world.time == 0.0 and world.steps == 0 and world.threads == 1
    with pytest.raises(sphfsi.InputError, match="there is no body named 'crate'"):
        world.body_state("crate")
    # A body by name is the body by id.
    assert world.body_state("box").position.tolist() == world.body_state(box).position.tolist()
