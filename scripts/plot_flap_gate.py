#!/usr/bin/env python3
"""Hinged flap gate (demos/scenes/flap_gate.json): the gate's opening angle over time from
bodies.csv (rotation about the hinge axis y) and a snapshot coloured by pressure.

    python3 scripts/plot_flap_gate.py out/flap_gate
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import demo_plot as dp  # noqa: E402


def main():
    run = sys.argv[1] if len(sys.argv) > 1 else "out/flap_gate"
    dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(run, "flap_gate.png")
    info = dp.run_info(run)
    c = dp.read_bodies(os.path.join(run, "bodies.csv"))["flap"]
    t = c["time"]
    # The flap opens downstream (+x at its bottom): a negative rotation about +y.
    angle = -np.degrees([dp.rotation_about("y", q) for q in zip(c["qw"], c["qx"], c["qy"], c["qz"])])
    k = int(np.argmax(angle))
    print(f"flap gate: {info['particles']['fluid']} fluid particles, to t = {info['simulated_time']:.3g} s, "
          f"{info['wall_time']:.0f} s wall ({info['status']})")
    for tq in (0.1, 0.25, 0.5, 1.0):
        if tq <= t[-1] + 1e-9:
            print(f"  opening angle at t = {tq:g} s: {np.interp(tq, t, angle):.1f} deg")
    print(f"  largest opening {angle[k]:.1f} deg at t = {t[k]:.2f} s")
    fig, (a1, a2) = dp.plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [1, 1.6]})
    a1.plot(t, angle)
    a1.set_xlabel("t [s]")
    a1.set_ylabel("opening angle [deg]")
    a1.grid(alpha=0.3)
    a1.set_title(f"gate angle (largest {angle[k]:.0f} deg at {t[k]:.2f} s)", fontsize=9)
    sc, tf = dp.snapshot(a2, run, min(0.25, t[-1]), field="pressure", normal="y", vmin=0, vmax=2000,
                         ylim=(-0.03, 0.3))
    a2.set_title(f"t = {tf:.2f} s, slice two spacings thick", fontsize=9)
    fig.colorbar(sc, ax=a2, shrink=0.7, label="pressure [Pa]")
    fig.tight_layout()
    fig.savefig(dst, dpi=80)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
