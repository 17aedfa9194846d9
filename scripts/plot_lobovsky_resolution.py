#!/usr/bin/python3
"""The Lobovsky et al. (2014) dam break at several spacings: sensors 1 and 2 against the
experiment, and the impact time against the spacing.

Usage: python3 scripts/plot_lobovsky_resolution.py OUT.png DX=DIR/probes.csv [DX@NOTE=...]
  DX in mm; a run with @NOTE (another setting, e.g. "5@alpha 0.01") is drawn and marked but
  left out of the fit; each probes.csv is fsi-run's, from demos/scenes/lobovsky_dam_break.json run with
  --set output.interval=0.00025 (and the spacing's overrides, docs/VALIDATION.md).
The impact is the first sample at which sensor 1 reads more than 0.1 rho g H, as in
tests/test_lobovsky.cpp; the line through the impact times is a least-squares fit in dx.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

H, G, RHO = 0.3, 9.81, 997.0
SENSOR2_MEDIAN = [
    (2.00, 0.000), (2.40, 0.001), (2.45, 0.001), (2.50, 1.554), (2.55, 1.802), (2.60, 1.860),
    (2.65, 1.755), (2.70, 1.609), (2.80, 1.379), (2.90, 1.106), (3.00, 0.919), (3.25, 0.689),
    (3.50, 0.617), (3.75, 0.600), (4.00, 0.590), (4.50, 0.584), (5.00, 0.581), (5.50, 0.590),
    (5.75, 0.649), (6.00, 0.843), (6.25, 0.854), (6.50, 0.799), (7.00, 0.664)]
IMPACT, IMPACT_SCATTER = 2.45, 0.07


def read(path):
    """{probe: ([t*], [p / rho g H])} from fsi-run's probes.csv."""
    scale, ph = math.sqrt(G / H), RHO * G * H
    out = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["quantity"] != "pressure":
                continue
            v = float(r["value"])
            t, p = out.setdefault(r["probe"], ([], []))
            t.append(float(r["time"]) * scale)
            p.append(v / ph if math.isfinite(v) else 0.0)
    return out


def main(dst, runs):
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(8, 10))
    impacts = []
    others = []
    for dx, note, path in runs:
        d = read(path)
        t1, p1 = d["sensor1"]
        t_imp = next(t for t, p in zip(t1, p1) if p > 0.1)
        (others if note else impacts).append((dx, t_imp, note))
        label = "dx = %g mm (%d over H)" % (dx, round(300 / dx)) + (", " + note if note else "")
        a1.plot(t1, p1, lw=0.7, label=label)
        a2.plot(*d["sensor2"], lw=0.7, label=label)
    a2.plot([a for a, _ in SENSOR2_MEDIAN], [b for _, b in SENSOR2_MEDIAN], "k--",
            label="experiment: median of 100 runs")
    for ax, name in ((a1, "sensor 1 (3 mm), the impact"), (a2, "sensor 2 (15 mm)")):
        ax.axvspan(IMPACT - IMPACT_SCATTER, IMPACT + IMPACT_SCATTER, color="0.9", zorder=0)
        ax.set_ylabel("p / (rho g H)")
        ax.set_title(name + "; grey: the experiment's impact time and its scatter", fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
    a1.set_xlim(2.2, 3.0)
    a1.set_ylim(-1, 30)
    a2.set_xlim(1.5, 7.0)
    a2.set_ylim(-0.5, 4)
    a2.set_xlabel("t sqrt(g / H)")
    xs, ys = [x for x, _, _ in impacts], [y for _, y, _ in impacts]
    a3.plot(xs, ys, "o", label="ours, the scene's settings")
    for x, y, note in others:
        a3.plot([x], [y], "s", label="ours, " + note)
    if len(impacts) > 1:
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        slope = sum((x - mx) * (y - my) for x, y, _ in impacts) / sum((x - mx) ** 2 for x in xs)
        t0 = my - slope * mx
        a3.plot([0, max(xs)], [t0, t0 + slope * max(xs)], "-", lw=0.8,
                label="fit: t* = %.3f + %.4f dx/mm" % (t0, slope))
    a3.axhspan(IMPACT - IMPACT_SCATTER, IMPACT + IMPACT_SCATTER, color="0.9", zorder=0,
               label="experiment: 2.45 +- 0.07")
    a3.set_xlim(0, max(xs) * 1.1)
    a3.set_xlabel("dx, mm")
    a3.set_ylabel("impact t sqrt(g / H)")
    a3.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    for dx, t, note in impacts + others:
        print("dx %g mm%s: impact t* %.3f" % (dx, " (" + note + ")" if note else "", t))


if __name__ == "__main__":
    runs = []
    for a in sys.argv[2:]:
        key, path = a.split("=", 1)
        dx, _, note = key.partition("@")
        runs.append((float(dx), note, path))
    main(sys.argv[1], runs)
