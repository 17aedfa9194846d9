#!/usr/bin/env python3
"""Checks scripts/vtk_read.py against fsi-run's own output (run by ctest, label fast):

    python3 scripts/check_vtk_read.py FSI_RUN SCENE.json WORKDIR

Runs the scene for a few steps twice, with raw and with base64 VTK encoding, and checks that
the reader gives the particle and marker counts of run.json, the same data for both encodings,
one frame per .pvd entry, and (for box bodies) surfaces centred on bodies.csv's centre of mass.
"""
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import demo_plot  # noqa: E402
import vtk_read  # noqa: E402


def run(fsi_run, scene, out, encoding):
    subprocess.run([fsi_run, scene, "--out", out, "--threads", "1", "--set", "solver.fixed_dt=1e-4",
                    "--set", "end_time=3e-4", "--set", "output.interval=1e-4",
                    "--set", f"output.encoding={encoding}"], check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "run.json")) as f:
        return json.load(f)


def main():
    fsi_run, scene, work = sys.argv[1:4]
    raw, b64 = os.path.join(work, "raw"), os.path.join(work, "base64")
    info = run(fsi_run, scene, raw, "raw")
    run(fsi_run, scene, b64, "base64")
    frames = vtk_read.series(os.path.join(raw, "fluid.pvd"))
    assert len(frames) == info["frames"], (len(frames), info["frames"])
    for stem in ("fluid", "markers", "bodies"):
        for (t1, p1), (t2, p2) in zip(vtk_read.series(os.path.join(raw, stem + ".pvd")),
                                      vtk_read.series(os.path.join(b64, stem + ".pvd"))):
            a, b = vtk_read.read(p1), vtk_read.read(p2)
            assert t1 == t2 and np.array_equal(a.points, b.points), (stem, p1)
            for k in a.point:
                assert np.array_equal(a.point[k], b.point[k]), (stem, k)
            assert len(a.polys) == len(b.polys)
    last = vtk_read.read(frames[-1][1])
    assert len(last.points) == info["particles"]["fluid"], (len(last.points), info["particles"])
    assert last.point["velocity"].shape == (len(last.points), 3)
    assert len(np.unique(last.point["id"])) == len(last.points)
    mk = vtk_read.read(vtk_read.series(os.path.join(raw, "markers.pvd"))[-1][1])
    assert len(mk.points) == info["particles"]["markers"]
    bodies = demo_plot.read_bodies(os.path.join(raw, "bodies.csv"))
    surf = vtk_read.read(vtk_read.series(os.path.join(raw, "bodies.pvd"))[-1][1])
    for i, b in enumerate(info["scene"]["bodies"]):
        if b["shape"] != "box":
            continue
        cells = np.nonzero(surf.cell["body"] == i)[0]
        verts = np.unique(np.concatenate([surf.polys[c] for c in cells]))
        centre = surf.points[verts].mean(axis=0)
        c = bodies[b["name"]]
        com = np.array([c["x"][-1], c["y"][-1], c["z"][-1]])
        assert np.linalg.norm(centre - com) < 1e-12, (b["name"], centre, com)
    print(f"vtk_read: {info['frames']} frames, {len(last.points)} fluid particles, {len(mk.points)} "
          f"markers, {len(surf.polys)} body polygons; raw and base64 agree")


if __name__ == "__main__":
    main()
