#!/usr/bin/python3
"""Resolution studies (docs/VALIDATION.md "Resolution studies"): the error of the submerged
cube's and sphere's buoyancy against rho g V, and of the floating box's draft against half its
height, over the number of particles across the body, one plot per case.

Usage: build/demos/resolution_study --case cube --across 8 ... | grep ^csv, >> out/resolution.csv
       /usr/bin/python3 scripts/plot_resolution.py out/resolution.csv docs
writes docs/resolution_cube.png, docs/resolution_sphere.png, docs/resolution_floating.png for the
cases present in the file (the figures of docs/VALIDATION.md are in docs/data/resolution.csv).
Lines are resolution_study's "csv," lines, other lines are skipped; for the same case, approach,
margin, damping, averaging window and resolution the last line counts. One curve per case,
approach, margin, damping and window. The sphere's lines whose damping column ends in "rings"
are of its mirror-symmetric sampling (2026-12-25); its other lines, of the Fibonacci spiral
before it, are drawn dashed and faint.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FIELDS = ["tag", "case", "approach", "across", "margin", "damping", "dx", "width", "depth", "fluid",
          "markers", "steps", "wall_s", "t_settle", "t_end", "figure", "expected", "error_pct",
          "min", "max", "extra", "volume_draft_error_pct"]
TITLES = {
    "cube": "Fixed cube submerged in a 3D tank: fluid force vs rho g V",
    "sphere": "Fixed sphere submerged in a 3D tank: fluid force vs rho g V",
    "floating": "Box of density 500 floating in a 3D tank: draft vs L/2",
}
TARGET = 2.0  # percent, at 8 across (issue #8 item 6)


def read(path):
    rows = {}
    with open(path) as f:
        for line in f:
            if not line.startswith("csv,"):
                continue
            r = dict(zip(FIELDS, line.strip().split(",")))
            key = (r["case"], r["approach"], r["margin"], r["damping"], r["t_settle"], r["t_end"],
                   int(r["across"]))
            rows[key] = r
    return rows


def main(src, outdir):
    rows = read(src)
    for case in ["cube", "sphere", "floating"]:
        series = {}
        for (c, approach, margin, damping, t0, t1, across), r in rows.items():
            if c != case:
                continue
            label = f"Approach {approach}, margin {margin} L, {damping}, t = {t0}-{t1} s"
            series.setdefault(label, []).append((across, float(r["error_pct"])))
        if not series:
            continue
        fig, ax = plt.subplots(figsize=(6.4, 4.2 + 0.18 * len(series)))
        ax.axhspan(-TARGET, TARGET, color="0.9", label=f"target +-{TARGET:g}% (at 8 across)")
        ax.axhline(0.0, color="0.5", lw=0.8)
        markers = iter("osD^v<>ph*X")
        for label, pts in sorted(series.items()):
            pts.sort()
            old = case == "sphere" and "rings" not in label
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=next(markers),
                    label=label + (" (spiral, before)" if old else ""),
                    ls="--" if old else "-", alpha=0.45 if old else 1.0, lw=0.9 if old else 1.5)
        ax.set_xscale("log", base=2)
        ax.set_xticks([4, 8, 16])
        ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.set_xlabel("particles across the body")
        ax.set_ylabel("error, %")
        ax.set_title(TITLES[case], fontsize=10)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14))
        ax.grid(True, which="both", lw=0.3)
        fig.tight_layout()
        dst = f"{outdir}/resolution_{case}.png"
        fig.savefig(dst, dpi=110)
        print("wrote", dst)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
