#!/usr/bin/env python3
"""Plots the transient Poiseuille profiles written by poiseuille_demo against the exact series
(TR-2015-09 Fig. 3): python3 scripts/plot_poiseuille.py docs/data/poiseuille_profiles.csv docs/poiseuille.png"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

src = sys.argv[1] if len(sys.argv) > 1 else "docs/data/poiseuille_profiles.csv"
dst = sys.argv[2] if len(sys.argv) > 2 else "docs/poiseuille.png"
rows = defaultdict(list)
with open(src) as f:
    for r in csv.DictReader(f):
        rows[(int(r["approach"]), float(r["t"]))].append(
            (float(r["z"]) * 1e3, float(r["u_sph"]) * 1e3, float(r["u_exact"]) * 1e3))
if not rows:
    sys.exit(f"{src}: no profile rows")
fig, ax = plt.subplots(figsize=(7, 5))
times = sorted({t for _, t in rows})
colors = plt.cm.viridis([i / max(1, len(times) - 1) for i in range(len(times))])
markers = {1: "*", 2: "o"}
for (ap, t), pts in sorted(rows.items()):
    pts.sort()
    z = [p[0] for p in pts]
    c = colors[times.index(t)]
    ax.plot([p[1] for p in pts], z, markers[ap], color=c, ms=5 if ap == 2 else 7, mfc="none" if ap == 2 else c,
            label=f"Approach {ap}" if t == times[0] else None)
    if ap == min(a for a, _ in rows):
        ax.plot([p[2] for p in pts], z, "-", color=c, lw=1.2, label=f"exact, t = {t:g} s")
ax.set_xlabel("u [mm/s]")
ax.set_ylabel("z [mm]")
ax.set_title("Transient Poiseuille flow (TR-2015-09 Sec. 3.1): SPH against the exact series", fontsize=10)
ax.legend(fontsize=8, loc="upper left")
ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(dst, dpi=120)
print(f"wrote {dst}")
