#!/usr/bin/env python3
"""Floating box released off equilibrium (demos/scenes/floating_heave_roll.json): heave, draft
and roll over time from bodies.csv, against the Archimedes draft (rho_s / rho_f) H.

    python3 scripts/plot_floating.py out/floating

The draft is the depth of the box's bottom centre below the free surface: the mean of the two
elevation probes near the tank's ends minus (z_c - h cos theta), h the half height and theta
the roll angle. The final draft is the mean over the last 0.5 s (about one heave period).
"""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import demo_plot as dp  # noqa: E402


def main():
    run = sys.argv[1] if len(sys.argv) > 1 else "out/floating"
    dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(run, "floating.png")
    info = dp.run_info(run)
    scene = info["scene"]
    body = scene["bodies"][0]
    hz = body["half_extents"][2]
    rho_s, rho_f = body["density"], scene["fluid"]["density"]
    expected = rho_s / rho_f * 2 * hz
    b = dp.read_bodies(os.path.join(run, "bodies.csv"))[body["name"]]
    t = b["time"]
    theta = np.array([dp.rotation_about("y", q) for q in zip(b["qw"], b["qx"], b["qy"], b["qz"])])
    probes = dp.read_probes(os.path.join(run, "probes.csv"))
    surf = [probes[(p["name"], "elevation")] for p in scene["probes"] if p["type"] == "elevation"]
    level = np.mean([np.interp(t, ts, zs) for ts, zs in surf], axis=0)
    draft = level - (b["z"] - hz * np.cos(theta))
    last = t >= t[-1] - 0.5
    final, final_roll = float(np.mean(draft[last])), float(np.mean(np.degrees(theta[last])))
    spread = float(draft[last].max() - draft[last].min())
    err = 100 * (final - expected) / expected
    print(f"floating box {2 * body['half_extents'][0]:g} x {2 * hz:g} m, density {rho_s:g}: released "
          f"{draft[0] - expected:+.4f} m off its draft, tilted {math.degrees(theta[0]):.1f} deg; "
          f"{info['wall_time']:.0f} s wall")
    print(f"final draft (t >= {t[-1] - 0.5:.2f} s) {final:.5f} m, Archimedes {expected:.5f} m: error "
          f"{err:+.2f}% (range {spread * 1e3:.2f} mm); final roll {final_roll:+.2f} deg "
          f"(max |roll| in that window {np.degrees(np.abs(theta[last])).max():.2f} deg)")

    fig, (a1, a2) = dp.plt.subplots(2, 1, figsize=(7.5, 6), sharex=True)
    a1.plot(t, draft * 1e3, label="draft of the bottom centre (SPH)")
    a1.axhline(expected * 1e3, color="k", ls="--", lw=1, label=f"Archimedes {expected * 1e3:.1f} mm")
    a1.set_ylabel("heave: draft [mm]")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a1.set_title(f"floating box released off equilibrium: final draft {final * 1e3:.2f} mm "
                 f"({err:+.1f}%), final roll {final_roll:+.2f} deg", fontsize=9)
    a2.plot(t, np.degrees(theta), color="C2")
    a2.axhline(0, color="k", lw=0.8)
    a2.set_ylabel("roll about y [deg]")
    a2.set_xlabel("t [s]")
    a2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(dst, dpi=90)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
