#!/usr/bin/env python3
"""Dam break against Martin & Moyce (1952): the surge front Z = x / a against T = t sqrt(2 g / a)
from the `front` probe of demos/scenes/dam_break_2d.json, with the RMS error of Z at the data's T.

    python3 scripts/plot_dam_break.py out/dam_break

The front probe gives the largest particle centre along +x; the fluid's edge is half a spacing
beyond it, so the plotted front is probe + dx/2 (Z = 1 at t = 0).
"""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import demo_plot as dp  # noqa: E402

# Martin, J. C. & Moyce, W. J. (1952), "An experimental study of the collapse of liquid columns
# on a rigid horizontal plane", Phil. Trans. R. Soc. Lond. A 244, 312-324: surge front of a
# column of width a = 2.25 in and height 2a (as tabulated in the project's validation data).
MM_T = np.array([0.832, 1.219, 1.997, 2.547, 3.345, 4.034, 4.418, 5.091, 5.685, 6.306])
MM_Z = np.array([1.217, 1.474, 2.292, 2.995, 4.134, 4.944, 5.881, 6.980, 7.945, 8.966])


def main():
    run = sys.argv[1] if len(sys.argv) > 1 else "out/dam_break"
    dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(run, "dam_break.png")
    info = dp.run_info(run)
    scene = info["scene"]
    dx = scene["solver"]["spacing"]
    col = next(b for b in scene["fluid_blocks"] if b["name"] == "column")
    a = col["hi"][0] - col["lo"][0]
    g = -scene["gravity"][2]
    t, x = dp.read_probes(os.path.join(run, "probes.csv"))[("front", "front")]
    T = t * math.sqrt(2 * g / a)
    Z = (x + 0.5 * dx - col["lo"][0]) / a
    ok = MM_T <= T.max()
    Zi = np.interp(MM_T[ok], T, Z)
    err = Zi - MM_Z[ok]
    rms = math.sqrt(float(np.mean(err ** 2)))
    late = MM_T[ok] >= 2.0
    rms_late = math.sqrt(float(np.mean(err[late] ** 2))) if late.any() else float("nan")
    print(f"dam break a = {a:g} m, dx = {dx:g} m ({a / dx:.0f} particles across), c0 = "
          f"{scene['fluid']['sound_speed']:g} m/s, to t = {info['simulated_time']:.3g} s "
          f"(T = {T.max():.2f}), {info['wall_time']:.0f} s wall")
    print("   T     Z_MM   Z_SPH   diff")
    for Tm, Zm, Zs in zip(MM_T[ok], MM_Z[ok], Zi):
        print(f"  {Tm:5.3f} {Zm:6.3f} {Zs:7.3f} {Zs - Zm:+6.3f}")
    print(f"RMS error of Z at the data's T: {rms:.3f} (all {ok.sum()} points), {rms_late:.3f} "
          f"(T >= 2); mean difference {np.mean(err):+.3f}")

    fig, (ax, ax2) = dp.plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1, 1.5]})
    ax.plot(T, Z, "-", color="C0", label=f"SPH, a = {a:g} m, a/dx = {a / dx:.0f}")
    ax.plot(MM_T, MM_Z, "ks", mfc="none", label="Martin & Moyce (1952), a = 2.25 in")
    ax.set_xlabel(r"$T = t\,\sqrt{2g/a}$")
    ax.set_ylabel(r"$Z = x_{front}/a$")
    ax.set_xlim(0, max(T.max(), MM_T.max()) * 1.02)
    ax.set_ylim(0.8, None)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"surge front: RMS error of Z {rms:.2f} (T >= 2: {rms_late:.2f})", fontsize=9)
    t_snap = 2.0 / math.sqrt(2 * g / a)
    sc, tf = dp.snapshot(ax2, run, t_snap, field="speed", normal="y", vmin=0,
                         vmax=math.sqrt(2 * g * 2 * a), markers=False, ylim=(-0.01, 2 * a + 0.01))
    ax2.set_title(f"t = {tf:.3f} s (T = {tf * math.sqrt(2 * g / a):.2f}), slice two spacings thick", fontsize=9)
    fig.colorbar(sc, ax=ax2, shrink=0.6, label="speed [m/s]")
    fig.tight_layout()
    fig.savefig(dst, dpi=90)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
