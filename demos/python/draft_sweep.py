#!/usr/bin/env python3
"""Floating-box draft against Archimedes over a sweep of box densities (docs/PYTHON.md).

A box of density rho_s floating in water of density rho_w sinks to the draft
rho_s / rho_w * height. Each case is the scene of demos/scenes/floating_box.json made
coarser (a 0.15 m wide, 0.1 m deep quasi-2D tank, dx = 6.25 mm), built from a dict with another
box density, released 10% of its height above its equilibrium and run for --end-time seconds;
the draft is the mean
over the last half of the run of the free surface (an elevation probe away from the box) minus
the box's bottom. The box may heave and drift but not turn: a square log is unstable upright
for density ratios between 0.21 and 0.79 and would roll 45 degrees, where "draft" means
something else.

    PYTHONPATH=build/python OMP_NUM_THREADS=1 python3 demos/python/draft_sweep.py [out.png]

Five cases of 2 s each: 3-7.5 minutes a case on a loaded 2-core machine (docs/PYTHON.md has
the figures).
"""
import argparse
import os
import pathlib
import sys
import time

import numpy as np

import sphfsi

RHO_W = 1000.0  # kg/m^3
HALF = 0.025  # the box's half size in x and z, m: a 5 cm square log
H, W = 0.1, 0.15  # water depth and tank width, m


def scene_dict(rho_s, dx, end_time, threads):
    ly = 6 * dx  # the period along y, which the box spans: six particles are enough
    height = 2 * HALF
    z_eq = H - rho_s / RHO_W * height + HALF  # the centre at Archimedes' draft
    return {
        "description": f"floating box of {rho_s:g} kg/m^3",
        # c0 = 10 sqrt(g H): density variations of 1%, as in floating_box.json.
        "fluid": {"density": RHO_W, "viscosity": 1e-6, "sound_speed": 10 * (9.81 * H) ** 0.5},
        "solver": {"spacing": dx, "artificial_viscosity": 0.1, "shepard_every": 20},
        "domain": {"periodic": [False, True, False]},
        "fluid_blocks": [{"name": "water", "lo": [0, 0, 0], "hi": [W, ly, H]}],
        "walls": [{"type": "tank", "name": "tank", "lo": [0, 0, 0], "hi": [W, ly, H + 0.05]}],
        "bodies": [{"name": "box", "shape": "box", "half_extents": [HALF, ly / 2, HALF], "density": rho_s,
                    "position": [W / 2, ly / 2, z_eq + 0.1 * height],
                    "linear_factor": [1, 0, 1], "angular_factor": [0, 0, 0]}],
        "probes": [{"name": "surface", "type": "elevation", "position": [0.025, ly / 2, 0]}],
        "end_time": end_time,
        "threads": threads,
    }


def draft(rho_s, dx, end_time, threads):
    world = sphfsi.build_world(sphfsi.scene_from_dict(scene_dict(rho_s, dx, end_time, threads)))
    box, surface = world.find_body("box"), world.find_probe("surface")
    samples = []
    sample_every = 0.01  # s
    t = 0.0
    while world.time < end_time * (1 - 1e-12):
        t = min(t + sample_every, end_time)
        world.advance_to(t)
        if world.time >= 0.5 * end_time:
            bottom = world.body_state(box).position[2] - HALF
            samples.append(world.read_probe(surface)["elevation"] - bottom)
    return float(np.mean(samples)), float(np.std(samples)), world.fluid_count


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("png", nargs="?", default="out/draft_sweep.png", help="the plot (default: %(default)s)")
    ap.add_argument("--densities", type=float, nargs="+", default=[300, 450, 600, 750, 900],
                    help="box densities, kg/m^3")
    ap.add_argument("--dx", type=float, default=0.00625, help="particle spacing, m")
    ap.add_argument("--end-time", type=float, default=2.0, help="simulated time per case, s")
    ap.add_argument("--threads", type=int, default=int(os.environ.get("OMP_NUM_THREADS", "1")))
    args = ap.parse_args()

    height = 2 * HALF
    rows = []
    print(f"{'rho_s':>7} {'draft, m':>9} {'Archimedes':>10} {'error':>7} {'std, m':>8}   wall s")
    for rho_s in args.densities:
        start = time.time()
        d, sd, n = draft(rho_s, args.dx, args.end_time, args.threads)
        exact = rho_s / RHO_W * height
        rows.append((rho_s, d, exact, sd))
        print(f"{rho_s:7.0f} {d:9.5f} {exact:10.5f} {100 * (d / exact - 1):+6.2f}% {sd:8.5f}   "
              f"{time.time() - start:6.1f}", flush=True)
    rho, sim, exact, sd = map(np.array, zip(*rows))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, ax_err) = plt.subplots(2, 1, figsize=(6, 6), sharex=True, height_ratios=[2, 1])
    line = np.linspace(0.9 * rho.min(), 1.05 * rho.max(), 2)
    ax.plot(line, 1000 * line / RHO_W * height, "k-", label=r"Archimedes $\rho_s/\rho_w\,h$")
    ax.errorbar(rho, 1000 * sim, yerr=1000 * sd, fmt="o", color="C0", capsize=3,
                label=f"SPH, dx = {1000 * args.dx:g} mm (mean, std over t > {args.end_time / 2:g} s)")
    ax.set_ylabel("draft, mm")
    ax.set_title("Floating box (5 cm square, quasi-2D): draft against density")
    ax.legend()
    ax.grid(alpha=0.3)
    ax_err.axhline(0, color="k", lw=0.8)
    ax_err.plot(rho, 100 * (sim / exact - 1), "o-", color="C0")
    ax_err.set_xlabel(r"box density $\rho_s$, kg/m$^3$")
    ax_err.set_ylabel("draft error, %")
    ax_err.grid(alpha=0.3)
    fig.tight_layout()
    out = pathlib.Path(args.png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    sys.exit(main())
