#!/usr/bin/env python3
"""TR-2015-09 Fig. 4: the bucket drop (demos/scenes/bucket.json) for Approach 1 and 2, side by
side: vertical mid-slices coloured by pressure (fluid dots, BCE markers squares), and the count
of particles that got through the bucket's walls or floor.

    python3 scripts/plot_bucket.py out/bucket     # reads out/bucket/a1 and out/bucket/a2

The leak count follows tests/test_bucket.cpp, sampled at the output frames (every 5 ms) instead
of every step: a particle below the rim that is outside the bucket and not over its cavity has
got through (it cannot come back); a particle in the solid deeper than dx/2 has penetrated it;
a particle that went over the rim has spilled (not a leak).
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import demo_plot as dp  # noqa: E402
import vtk_read  # noqa: E402

# meshes/bucket.obj: outer 0.14 x 0.14 x 0.12 m, cavity 0.10 x 0.10 m above a 0.02 m floor; its
# origin (bottom centre) at ORIGIN in demos/scenes/bucket.json.
ORIGIN = np.array([0.1, 0.1, 0.0])
OUTER, CAVITY, FLOOR, RIM = 0.07, 0.05, 0.02, 0.12


def classify(points):
    """(over the rim, through: outside below the rim, depth inside the solid [m], in cavity)."""
    x = points - ORIGIN
    ax, ay, z = np.abs(x[:, 0]), np.abs(x[:, 1]), x[:, 2]
    over_cavity = (ax < CAVITY) & (ay < CAVITY)
    in_cavity = over_cavity & (z >= FLOOR)
    above = z >= RIM
    outside = (ax > OUTER) | (ay > OUTER) | (z < 0.0)
    # Depth inside the solid: distance to the nearest of its surfaces (outer faces, cavity box).
    dcx, dcy, dcz = np.maximum(ax - CAVITY, 0), np.maximum(ay - CAVITY, 0), np.maximum(FLOOR - z, 0)
    to_cavity = np.sqrt(dcx ** 2 + dcy ** 2 + dcz ** 2)
    depth = np.minimum.reduce([OUTER - ax, OUTER - ay, z, RIM - z, to_cavity])
    solid = ~in_cavity & ~above & ~outside
    return above, ~in_cavity & ~above & outside, np.where(solid, depth, 0.0), in_cavity


def leaks(run_dir, dx):
    spilled, through, deep = set(), set(), set()
    deepest = 0.0
    for _, path in vtk_read.series(os.path.join(run_dir, "fluid.pvd")):
        d = vtk_read.read(path)
        ids = d.point["id"]
        above, out, depth, _ = classify(d.points)
        spilled.update(ids[above].tolist())
        fresh = ~np.isin(ids, list(spilled)) if spilled else np.ones(len(ids), bool)
        through.update(ids[out & fresh].tolist())
        deep.update(ids[(depth > 0.5 * dx) & fresh].tolist())
        if np.any(fresh):
            deepest = max(deepest, float(depth[fresh].max()))
    return len(through), len(deep), len(spilled), deepest


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "out/bucket"
    dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(root, "bucket.png")
    runs = [(1, os.path.join(root, "a1")), (2, os.path.join(root, "a2"))]
    times = [0.01, 0.15]
    fig, axes = dp.plt.subplots(len(times), 2, figsize=(8.5, 3.6 * len(times)), squeeze=False,
                                constrained_layout=True)
    counts = {}
    for col, (ap, run) in enumerate(runs):
        info = dp.run_info(run)
        dx = info["scene"]["solver"]["spacing"]
        n = info["particles"]["fluid"]
        counts[ap] = leaks(run, dx)
        through, deep, spilled, deepest = counts[ap]
        print(f"Approach {ap}: of {n} fluid particles {through} got through the walls or floor, "
              f"{deep} went deeper than dx/2 into them (deepest {deepest / dx:.2f} dx), {spilled} "
              f"spilled over the rim (sampled every {info['scene']['output']['interval']:g} s to "
              f"t = {info['simulated_time']:.3g} s; run {info['status']}, {info['wall_time']:.0f} s wall)")
        for row, t in enumerate(times):
            ax = axes[row][col]
            sc, tf = dp.snapshot(ax, run, t, field="pressure", normal="y", at=ORIGIN[1],
                                 thickness=2.01 * dx, vmin=-2e3, vmax=2e4, cmap="jet", marker_color=None,
                                 bodies=False, xlim=(0.02, 0.18), ylim=(-0.01, 0.14))
            ax.set_title(f"Approach {ap}, t = {tf:.3f} s\n{through} through, {deep} deeper than dx/2",
                         fontsize=9)
    cb = fig.colorbar(sc, ax=axes, shrink=0.8)
    cb.set_label("pressure [Pa] (dots: fluid, squares: BCE markers)")
    fig.suptitle("Water column thrown into a bucket at 1 m/s (TR-2015-09 Fig. 4), slice 0.0975 <= y <= 0.1025 m",
                 fontsize=10)
    fig.savefig(dst, dpi=90)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
