#!/usr/bin/env python3
"""Wave tank (demos/scenes/wave_tank.json): the free-surface gauges, the piston's stroke and the
floating box's heave and roll over time, and a snapshot.

    python3 scripts/plot_wave_tank.py out/wave_tank
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import demo_plot as dp  # noqa: E402


def main():
    run = sys.argv[1] if len(sys.argv) > 1 else "out/wave_tank"
    dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(run, "wave_tank.png")
    info = dp.run_info(run)
    scene = info["scene"]
    probes = dp.read_probes(os.path.join(run, "probes.csv"))
    bodies = dp.read_bodies(os.path.join(run, "bodies.csv"))
    depth = max(b["hi"][2] for b in scene["fluid_blocks"])
    fig, axes = dp.plt.subplots(3, 1, figsize=(10, 9), gridspec_kw={"height_ratios": [1, 1, 1.1]})
    ax = axes[0]
    print(f"wave tank: {info['particles']['fluid']} fluid particles, to t = {info['simulated_time']:.3g} s, "
          f"{info['wall_time']:.0f} s wall ({info['status']})")
    for p in scene["probes"]:
        if p["type"] != "elevation":
            continue
        t, z = probes[(p["name"], "elevation")]
        eta = (z - depth) * 1e3
        ax.plot(t, eta, label=f"gauge x = {p['position'][0]:g} m")
        late = t >= 0.5 * t[-1]
        print(f"  {p['name']}: surface elevation range {eta[late].min():+.1f} .. {eta[late].max():+.1f} mm "
              f"(wave height {eta[late].max() - eta[late].min():.1f} mm over t >= {0.5 * t[-1]:.2f} s)")
    ax.set_ylabel("surface elevation [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    ax.set_title("free-surface gauges (elevation probes) above the still level", fontsize=9)
    ax = axes[1]
    for b in scene["bodies"]:
        c = bodies[b["name"]]
        if b["motion"] == "kinematic":
            ax.plot(c["time"], (c["x"] - c["x"][0]) * 1e3, "k--", lw=0.8, label=f"{b['name']} x - x0")
        else:
            ax.plot(c["time"], (c["z"] - c["z"][0]) * 1e3, label=f"{b['name']} heave z - z0")
            roll = np.degrees([dp.rotation_about("y", q) for q in zip(c["qw"], c["qx"], c["qy"], c["qz"])])
            ax.plot(c["time"], roll, lw=0.8, label=f"{b['name']} roll [deg]")
            late = c["time"] >= 0.5 * c["time"][-1]
            print(f"  {b['name']}: heave range {1e3 * (c['z'][late].min() - c['z'][0]):+.1f} .. "
                  f"{1e3 * (c['z'][late].max() - c['z'][0]):+.1f} mm, roll up to {np.abs(roll).max():.1f} deg, "
                  f"drift {1e3 * (c['x'][-1] - c['x'][0]):+.1f} mm")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[mm], roll [deg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    sc, tf = dp.snapshot(axes[2], run, info["simulated_time"], field="speed", normal="y", vmin=0, vmax=0.4,
                         ylim=(-0.04, 0.25))
    axes[2].set_title(f"t = {tf:.2f} s, slice two spacings thick", fontsize=9)
    fig.colorbar(sc, ax=axes[2], shrink=0.8, label="speed [m/s]")
    fig.tight_layout()
    fig.savefig(dst, dpi=80)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
