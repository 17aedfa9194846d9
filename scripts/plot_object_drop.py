#!/usr/bin/env python3
"""Object drop (demos/scenes/object_drop.json): snapshots of the mid-slice (y = 0.1 m, fluid and
markers coloured by speed, bodies drawn projected) and the bodies' heights over time.

    python3 scripts/plot_object_drop.py out/object_drop
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import demo_plot as dp  # noqa: E402


def main():
    run = sys.argv[1] if len(sys.argv) > 1 else "out/object_drop"
    dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(run, "object_drop.png")
    info = dp.run_info(run)
    scene = info["scene"]
    bodies = dp.read_bodies(os.path.join(run, "bodies.csv"))
    t_end = info["simulated_time"]
    fig, axes = dp.plt.subplots(2, 2, figsize=(11, 5.5), constrained_layout=True)
    snaps = [0.0, 0.15, t_end]
    sc = None
    for ax, t in zip([axes[0][0], axes[0][1], axes[1][0]], snaps):
        sc, tf = dp.snapshot(ax, run, t, field="speed", normal="y", at=0.1, vmin=0, vmax=0.6,
                             ylim=(-0.04, 0.28))
        ax.set_title(f"t = {tf:.2f} s, slice y = 0.1 m", fontsize=9)
    fig.colorbar(sc, ax=[axes[0][0], axes[0][1]], shrink=0.8, label="speed [m/s]")
    ax = axes[1][1]
    print(f"object drop: {info['particles']['fluid']} fluid particles, {info['particles']['markers']} "
          f"markers, to t = {t_end:.3g} s, {info['wall_time']:.0f} s wall ({info['status']})")
    for b in scene["bodies"]:
        c = bodies[b["name"]]
        ax.plot(c["time"], c["z"], label=f"{b['name']} ({b['density']:g} kg/m$^3$)")
        print(f"  {b['name']:9s} density {b['density']:6g}: centre of mass z {c['z'][0]:.3f} -> "
              f"{c['z'][-1]:.3f} m, lowest {c['z'].min():.3f} m, final speed "
              f"{np.linalg.norm([c['vx'][-1], c['vy'][-1], c['vz'][-1]]):.3f} m/s")
    surf = [p for p in scene["probes"] if p["type"] == "elevation"]
    if surf:
        ts, zs = dp.read_probes(os.path.join(run, "probes.csv"))[(surf[0]["name"], "elevation")]
        ax.plot(ts, zs, "k--", lw=0.8, label="free surface (gauge)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("centre of mass z [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("heights of the bodies", fontsize=9)
    fig.savefig(dst, dpi=80)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
