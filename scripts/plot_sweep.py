#!/usr/bin/python3
"""The benchmark's size sweep (docs/PERFORMANCE.md "Cost per particle-step against N"): wall
time per fluid-particle-step and peak bytes per particle against the fluid particle count.

Usage: build/demos/bench_dam_break --sweep default --threads 2 --steps 10 > docs/data/sweep.csv
       /usr/bin/python3 scripts/plot_sweep.py docs/data/sweep.csv docs/sweep.png
One curve per thread count; the band is +-20% about the median cost (issue #11's flatness goal).
"""
import csv
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(src, dst):
    rows = [r for r in csv.DictReader(open(src)) if r.get("fluid")]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    for threads in sorted({int(r["threads"]) for r in rows}):
        sel = sorted((r for r in rows if int(r["threads"]) == threads), key=lambda r: float(r["fluid"]))
        n = [float(r["fluid"]) for r in sel]
        cost = [float(r["wall_ns_per_fluid_step"]) for r in sel]
        mem = [float(r["peak_bytes_per_particle"]) for r in sel]
        med = statistics.median(cost)
        ax.plot(n, cost, "o-", label=f"{threads} thread{'s' if threads > 1 else ''}")
        ax.fill_between([min(n), max(n)], 0.8 * med, 1.2 * med, alpha=0.12)
        bx.plot(n, mem, "s-", label=f"{threads} thread{'s' if threads > 1 else ''}")
    ax.set_xscale("log")
    ax.set_xlabel("fluid particles")
    ax.set_ylabel("wall ns per fluid-particle-step")
    ax.set_title("3D dam break, h = 1.3 dx: cost per particle-step\n(band: median +-20%)")
    ax.set_ylim(bottom=0)
    ax.legend()
    bx.set_xscale("log")
    bx.axhline(250, color="k", ls="--", lw=1, label="goal 250 B")
    bx.set_xlabel("fluid particles")
    bx.set_ylabel("peak resident bytes per particle (fluid + markers)")
    bx.set_title("peak memory")
    bx.set_ylim(bottom=0)
    bx.legend()
    fig.tight_layout()
    fig.savefig(dst, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
