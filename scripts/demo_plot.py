"""Shared helpers of the demo plotting scripts (scripts/plot_*.py): reading fsi-run's CSV files
and drawing a particle snapshot (a slice of a 3D scene, projected on a plane) without ParaView.
"""
import csv
import json
import math
import os
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (re-exported for the plotting scripts)
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

import vtk_read  # noqa: E402

_AXES = {"x": 0, "y": 1, "z": 2}


def read_bodies(path):
    """bodies.csv as {body name: {column: numpy array}} in time order."""
    cols = defaultdict(lambda: defaultdict(list))
    with open(path) as f:
        for r in csv.DictReader(f):
            for k, v in r.items():
                if k != "body":
                    cols[r["body"]][k].append(float(v))
    return {b: {k: np.array(v) for k, v in c.items()} for b, c in cols.items()}


def read_probes(path):
    """probes.csv as {(probe, quantity): (times, values)}."""
    rows = defaultdict(list)
    with open(path) as f:
        for r in csv.DictReader(f):
            rows[(r["probe"], r["quantity"])].append((float(r["time"]), float(r["value"])))
    return {k: (np.array([t for t, _ in v]), np.array([x for _, x in v])) for k, v in rows.items()}


def run_info(out_dir):
    with open(os.path.join(out_dir, "run.json")) as f:
        return json.load(f)


def spacing(out_dir):
    return run_info(out_dir)["scene"]["solver"]["spacing"]


def quat_to_matrix(qw, qx, qy, qz):
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def rotation_about(axis, bodies_row):
    """The rotation angle (rad) about a world axis ("x", "y" or "z") of a body whose rotation is
    about that axis (a quasi-2D body): atan2 of the rotated in-plane unit vector."""
    R = quat_to_matrix(*bodies_row)
    k = _AXES[axis]
    a, b = (k + 1) % 3, (k + 2) % 3
    return math.atan2(R[b, a], R[a, a])


def field_values(d, field):
    if field == "speed":
        return np.linalg.norm(d.point["velocity"], axis=1)
    return d.point[field]


def snapshot(ax, out_dir, t, field="pressure", normal="y", at=None, thickness=None, vmin=None,
             vmax=None, markers=True, bodies=True, cmap="viridis", marker_color="0.75",
             xlim=None, ylim=None):
    """Draws the frame of out_dir nearest to time t on ax: the fluid particles (and BCE markers)
    within thickness / 2 of the plane normal to `normal` through `at` (default: the fluid's
    middle; default thickness two spacings), projected on that plane and coloured by `field`
    ("pressure", "density" or "speed"). Markers are squares of marker_color (None: coloured by
    the field too). The bodies' surfaces are drawn projected (filled, translucent). Returns the
    scatter (for a colour bar) and the frame's time."""
    dx = spacing(out_dir)
    thickness = thickness if thickness is not None else 2.01 * dx
    k = _AXES[normal]
    u, v = [i for i in range(3) if i != k]
    tf, path = vtk_read.frame_at(os.path.join(out_dir, "fluid.pvd"), t)
    fl = vtk_read.read(path)
    if at is None:
        at = 0.5 * (fl.points[:, k].min() + fl.points[:, k].max())
    val = field_values(fl, field)
    if vmin is None:
        vmin = float(np.percentile(val, 1))
    if vmax is None:
        vmax = float(np.percentile(val, 99))
    sel = np.abs(fl.points[:, k] - at) <= 0.5 * thickness
    layers = []
    mk_pvd = os.path.join(out_dir, "markers.pvd")
    if markers and os.path.exists(mk_pvd):
        mk = vtk_read.read(vtk_read.frame_at(mk_pvd, tf)[1])
        msel = np.abs(mk.points[:, k] - at) <= 0.5 * thickness
        layers.append((mk.points[msel], field_values(mk, field)[msel] if marker_color is None else marker_color, "s"))
    layers.append((fl.points[sel], val[sel], "o"))
    if xlim is None or ylim is None:
        allp = np.concatenate([p for p, *_ in layers]) if layers else fl.points
        xlim = xlim or (allp[:, u].min() - dx, allp[:, u].max() + dx)
        ylim = ylim or (allp[:, v].min() - dx, allp[:, v].max() + dx)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    # Marker size: one spacing across, in points^2 (from the axes' size in points).
    fig = ax.figure
    fig.canvas.draw()
    bbox = ax.get_window_extent().transformed(fig.dpi_scale_trans.inverted())
    pts_per_m = min(bbox.width * 72 / (xlim[1] - xlim[0]), bbox.height * 72 / (ylim[1] - ylim[0]))
    size = max(0.3, (0.9 * dx * pts_per_m) ** 2)
    sc = None
    for pts, vals, shape in layers:
        if isinstance(vals, str):
            s = ax.scatter(pts[:, u], pts[:, v], c=vals, s=size, marker=shape, linewidths=0, rasterized=True)
        else:
            s = ax.scatter(pts[:, u], pts[:, v], c=vals, s=size, marker=shape, cmap=cmap, vmin=vmin,
                           vmax=vmax, linewidths=0, rasterized=True)
        if shape == "o":
            sc = s
    if bodies and os.path.exists(os.path.join(out_dir, "bodies.pvd")):
        b = vtk_read.read(vtk_read.frame_at(os.path.join(out_dir, "bodies.pvd"), tf)[1])
        polys = [b.points[p][:, [u, v]] for p in b.polys]
        ax.add_collection(PolyCollection(polys, facecolors=(0.5, 0.5, 0.5, 0.08),
                                         edgecolors=(0.1, 0.1, 0.1, 0.5), linewidths=0.4))
    names = "xyz"
    ax.set_xlabel(f"{names[u]} [m]")
    ax.set_ylabel(f"{names[v]} [m]")
    return sc, tf
