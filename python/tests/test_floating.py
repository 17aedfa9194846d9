"""The floating box of demos/scenes/floating_box.json from Python: the same run as fsi-run's, bit
for bit (fast), and its draft against Archimedes within the C++ test's 3% (validation)."""
import csv
import subprocess

import numpy as np
import pytest

import sphfsi

END = 0.01  # s: about 85 steps, the box already moving in the fluid


def test_same_scene_through_fsi_run_and_python_is_bitwise_identical(scenes_dir, fsi_run, tmp_path):
    scene_file = scenes_dir / "floating_box.json"
    subprocess.run([str(fsi_run), str(scene_file), "--end-time", str(END), "--threads", "1",
                    "--out", str(tmp_path), "--set", "output.fluid=false", "--set", "output.markers=false",
                    "--set", "output.surfaces=false"], check=True, capture_output=True)
    with open(tmp_path / "bodies.csv") as f:
        last = list(csv.DictReader(f))[-1]

    scene = sphfsi.load_scene(str(scene_file))
    scene.threads = 1
    scene.end_time = END
    world = sphfsi.build_world(scene)
    # Whole steps while time < END (1 - 1e-12): the loop of fsi-run (fsi::run), which takes each
    # step whole and ends on the first step past end_time (advance_to would land on END).
    while world.time < END * (1 - 1e-12):
        world.step()
    box = world.find_body("box")
    s = world.body_state(box)
    F = world.fluid_force(box)

    # fsi-run writes the shortest text that reads back as the same double: == is exact.
    assert float(last["time"]) == world.time
    assert [float(last[k]) for k in ("x", "y", "z")] == s.position.tolist()
    assert [float(last[k]) for k in ("qw", "qx", "qy", "qz")] == s.orientation.tolist()
    assert [float(last[k]) for k in ("vx", "vy", "vz")] == s.velocity.tolist()
    assert [float(last[k]) for k in ("fx", "fy", "fz")] == F.tolist()
    # And it has moved: the comparison is of a run, not of the initial state.
    assert s.position[2] != scene.to_dict()["bodies"][0]["position"][2]


@pytest.mark.validation
def test_floating_box_draft_matches_archimedes(scenes_dir):
    # The C++ figure (tests/test_floating.cpp): mean draft over t = 1-3 s within 3% of
    # rho_s / rho_w * height = 0.025 m, with the free surface at the fluid's height H.
    scene = sphfsi.load_scene(str(scenes_dir / "floating_box.json"))
    scene.threads = 1
    d = scene.to_dict()
    H = d["fluid_blocks"][0]["hi"][2]
    half = d["bodies"][0]["half_extents"][2]
    expected = d["bodies"][0]["density"] / d["fluid"]["density"] * 2 * half
    world = sphfsi.build_world(scene)
    box = world.find_body("box")
    drafts = []
    while world.time < 3.0:
        world.step()
        if world.time >= 1.0:
            drafts.append(H - (world.body_state(box).position[2] - half))
    drafts = np.array(drafts)
    print(f"draft {drafts.mean():.5f} m, expected {expected:.5f} m, "
          f"error {100 * (drafts.mean() / expected - 1):.2f}%")
    assert drafts.mean() == pytest.approx(expected, rel=0.03)
    assert drafts.max() - drafts.min() < 0.1 * expected
