#!/usr/bin/env python3
"""Dam break hitting a floating box (demos/scenes/dam_break_box.json, the default scene): the
box's trajectory from bodies.csv and a mid-slice snapshot coloured by speed.

    python3 scripts/plot_dam_break_box.py out/dam_break_box
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import demo_plot as dp  # noqa: E402


def main():
    run = sys.argv[1] if len(sys.argv) > 1 else "out/dam_break_box"
    dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(run, "dam_break_box.png")
    info = dp.run_info(run)
    scene = info["scene"]
    body = scene["bodies"][0]
    c = dp.read_bodies(os.path.join(run, "bodies.csv"))[body["name"]]
    t = c["time"]
    pitch = np.degrees([dp.rotation_about("y", q) for q in zip(c["qw"], c["qx"], c["qy"], c["qz"])])
    print(f"dam break with a box: {info['particles']['fluid']} fluid particles, to t = "
          f"{info['simulated_time']:.3g} s, {info['wall_time']:.0f} s wall ({info['status']})")
    print(f"box: x {c['x'][0]:.3f} -> {c['x'][-1]:.3f} m (max {c['x'].max():.3f}), z {c['z'][0]:.3f} -> "
          f"{c['z'][-1]:.3f} m (max {c['z'].max():.3f}), largest pitch {np.abs(pitch).max():.1f} deg, "
          f"largest speed {np.sqrt(c['vx']**2 + c['vy']**2 + c['vz']**2).max():.2f} m/s")
    fig = dp.plt.figure(figsize=(11, 6.5))
    ax = fig.add_subplot(2, 1, 1)
    sc, tf = dp.snapshot(ax, run, 0.5, field="speed", normal="y", at=body["position"][1], vmin=0, vmax=2.5,
                         ylim=(-0.04, 0.45))
    ax.set_title(f"t = {tf:.2f} s, slice y = {body['position'][1]:g} m (the box's middle)", fontsize=9)
    fig.colorbar(sc, ax=ax, shrink=0.8, label="speed [m/s]")
    a2 = fig.add_subplot(2, 2, 3)
    a2.plot(t, c["x"], label="x")
    a2.plot(t, c["z"], label="z")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("centre of mass [m]")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    a3 = fig.add_subplot(2, 2, 4)
    a3.plot(c["x"], c["z"], "-", color="C3")
    a3.plot(c["x"][0], c["z"][0], "ko", ms=4, label="start")
    a3.set_xlabel("x [m]")
    a3.set_ylabel("z [m]")
    a3.grid(alpha=0.3)
    a3.legend(fontsize=8)
    a3.set_title(f"trajectory (pitch up to {np.abs(pitch).max():.0f} deg)", fontsize=9)
    fig.tight_layout()
    fig.savefig(dst, dpi=80)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
