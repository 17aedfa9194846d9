#!/usr/bin/env python3
"""Writes the small closed test meshes of meshes/ (plain Python, no extra packages).

    /usr/bin/python3 scripts/make_meshes.py [out_dir]      (default: meshes/ next to scripts/)

Every mesh is checked before it is written: each undirected edge used by exactly two triangles
in opposite directions, and a positive enclosed volume (outward normals). Coordinates in metres.

  cube.obj, cube.stl (binary), cube_ascii.stl   box 0.1 x 0.1 x 0.1 m centred on the origin
  icosphere.obj        icosahedron subdivided 3 times (1280 triangles), vertices at r = 0.05 m
  bucket.obj           a solid cup: outer box 0.14 x 0.14 x 0.12 m, cavity 0.10 x 0.10 m open at
                       the top, walls and floor 0.02 m thick; the file's origin at the centre of
                       the bottom face (so its centre of mass is not at the origin)
  l_shape.obj          an L (legs 0.1 m long, 0.03 m thick in the x-z plane) extruded 0.04 m in y;
                       non-convex, origin at the outer corner of the L
  cube_open.obj        cube.obj without its top face (4 open edges), for the error test
"""
import math
import os
import struct
import sys


def check_closed(name, verts, tris):
    directed = {}
    for t in tris:
        if len(set(t)) != 3:
            raise SystemExit(f"{name}: degenerate triangle {t}")
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            directed[(a, b)] = directed.get((a, b), 0) + 1
    for (a, b), n in directed.items():
        if n != 1 or directed.get((b, a), 0) != 1:
            raise SystemExit(f"{name}: edge {a}-{b} is not used once in each direction")
    vol = 0.0
    for a, b, c in tris:
        p, q, r = verts[a], verts[b], verts[c]
        vol += (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
                + p[2] * (q[0] * r[1] - q[1] * r[0])) / 6.0
    if not vol > 0.0:
        raise SystemExit(f"{name}: enclosed volume {vol} is not positive (inward normals)")
    return vol


def write_obj(path, verts, tris, comment):
    with open(path, "w") as f:
        f.write(f"# {comment}\n")
        for v in verts:
            f.write("v " + " ".join(repr(float(c)) for c in v) + "\n")
        for t in tris:
            f.write("f " + " ".join(str(i + 1) for i in t) + "\n")


def normal(verts, t):
    p, q, r = (verts[i] for i in t)
    u = [q[k] - p[k] for k in range(3)]
    w = [r[k] - p[k] for k in range(3)]
    n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
    s = math.sqrt(sum(c * c for c in n))
    return [c / s for c in n]


def write_stl_binary(path, verts, tris, comment):
    with open(path, "wb") as f:
        # The header must not start with "solid": some readers take that for ASCII.
        f.write(comment.encode()[:80].ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", *normal(verts, t)))
            for i in t:
                f.write(struct.pack("<3f", *verts[i]))
            f.write(struct.pack("<H", 0))


def write_stl_ascii(path, verts, tris, name):
    with open(path, "w") as f:
        f.write(f"solid {name}\n")
        for t in tris:
            f.write("  facet normal " + " ".join(repr(c) for c in normal(verts, t)) + "\n")
            f.write("    outer loop\n")
            for i in t:
                f.write("      vertex " + " ".join(repr(float(c)) for c in verts[i]) + "\n")
            f.write("    endloop\n  endfacet\n")
        f.write(f"endsolid {name}\n")


class Builder:
    """Vertices by exact position (shared between faces), triangles counter-clockwise from outside."""

    def __init__(self):
        self.verts, self.tris, self.index = [], [], {}

    def v(self, p):
        p = tuple(float(c) for c in p)
        if p not in self.index:
            self.index[p] = len(self.verts)
            self.verts.append(p)
        return self.index[p]

    def tri(self, a, b, c):
        self.tris.append((self.v(a), self.v(b), self.v(c)))

    def quad(self, a, b, c, d):  # a b c d counter-clockwise seen from outside
        self.tri(a, b, c)
        self.tri(a, c, d)


def box_faces(B, lo, hi):
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    B.quad((x0, y0, z0), (x0, y1, z0), (x1, y1, z0), (x1, y0, z0))  # -z
    B.quad((x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1))  # +z
    B.quad((x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1))  # -y
    B.quad((x0, y1, z0), (x0, y1, z1), (x1, y1, z1), (x1, y1, z0))  # +y
    B.quad((x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0))  # -x
    B.quad((x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1))  # +x


def cube(half):
    B = Builder()
    box_faces(B, (-half,) * 3, (half,) * 3)
    return B.verts, B.tris


def icosphere(radius, levels):
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
             (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    tris = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
            (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
            (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]

    def on_sphere(p):
        s = math.sqrt(sum(c * c for c in p))
        return tuple(radius * c / s for c in p)

    verts = [on_sphere(p) for p in verts]
    for _ in range(levels):
        mid = {}

        def midpoint(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                mid[key] = len(verts)
                verts.append(on_sphere([(verts[a][k] + verts[b][k]) / 2.0 for k in range(3)]))
            return mid[key]

        new = []
        for a, b, c in tris:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        tris = new
    return verts, tris


def bucket():
    a, b, h, f = 0.07, 0.05, 0.12, 0.02  # outer and inner half widths, height, floor
    B = Builder()
    O = [(-a, -a), (a, -a), (a, a), (-a, a)]  # counter-clockwise seen from +z
    I = [(-b, -b), (b, -b), (b, b), (-b, b)]
    B.quad(*[(x, y, 0.0) for x, y in reversed(O)])  # bottom, facing -z
    for k in range(4):
        (x0, y0), (x1, y1) = O[k], O[(k + 1) % 4]
        B.quad((x0, y0, 0.0), (x1, y1, 0.0), (x1, y1, h), (x0, y0, h))  # outer wall
        (u0, v0), (u1, v1) = I[k], I[(k + 1) % 4]
        B.quad((x0, y0, h), (x1, y1, h), (u1, v1, h), (u0, v0, h))  # rim, facing +z
        B.quad((u1, v1, f), (u0, v0, f), (u0, v0, h), (u1, v1, h))  # inner wall, facing the cavity
    B.quad(*[(x, y, f) for x, y in I])  # cavity floor, facing +z
    return B.verts, B.tris


def l_shape():
    # The L in the x-z plane, counter-clockwise seen from -y (x right, z up), extruded over
    # y in [0, w]. Triangulated as a fan from the reflex corner r.
    L, t, w = 0.1, 0.03, 0.04
    poly = [(0, 0), (L, 0), (L, t), (t, t), (t, L), (0, L)]
    r = 3
    fan = [(r, 4, 5), (r, 5, 0), (r, 0, 1), (r, 1, 2)]
    B = Builder()
    front = [(x, 0.0, z) for x, z in poly]  # y = 0 face, normal -y
    back = [(x, w, z) for x, z in poly]
    for i, j, k in fan:
        # Counter-clockwise in (x, z) seen from -y is counter-clockwise from outside at y = 0.
        B.tri(front[i], front[j], front[k])
        B.tri(back[i], back[k], back[j])
    n = len(poly)
    for i in range(n):
        j = (i + 1) % n
        B.quad(front[i], back[i], back[j], front[j])
    return B.verts, B.tris


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "meshes")
    os.makedirs(out, exist_ok=True)

    def p(name):
        return os.path.join(out, name)

    v, t = cube(0.05)
    vol = check_closed("cube", v, t)
    write_obj(p("cube.obj"), v, t, "box 0.1 x 0.1 x 0.1 m centred on the origin (scripts/make_meshes.py)")
    write_stl_binary(p("cube.stl"), v, t, "binary STL: box 0.1 m centred on the origin (make_meshes.py)")
    write_stl_ascii(p("cube_ascii.stl"), v, t, "cube")
    print(f"cube: {len(v)} vertices, {len(t)} triangles, volume {vol:.6e} m^3")

    # The open cube: the two triangles of the top face (+z) removed.
    top = [tri for tri in t if all(v[i][2] > 0 for i in tri)]
    open_t = [tri for tri in t if tri not in top]
    write_obj(p("cube_open.obj"), v, open_t, "cube.obj without its top face: an open mesh (make_meshes.py)")
    print(f"cube_open: {len(open_t)} triangles")

    v, t = icosphere(0.05, 3)
    vol = check_closed("icosphere", v, t)
    write_obj(p("icosphere.obj"), v, t, "icosphere, radius 0.05 m, icosahedron subdivided 3 times (make_meshes.py)")
    print(f"icosphere: {len(v)} vertices, {len(t)} triangles, volume {vol:.6e} m^3 "
          f"(sphere {4 / 3 * math.pi * 0.05 ** 3:.6e})")

    v, t = bucket()
    vol = check_closed("bucket", v, t)
    write_obj(p("bucket.obj"), v, t, "solid cup 0.14 x 0.14 x 0.12 m, cavity 0.10 x 0.10 m open at the top, "
              "walls and floor 0.02 m; origin at the bottom centre (make_meshes.py)")
    print(f"bucket: {len(v)} vertices, {len(t)} triangles, volume {vol:.6e} m^3 (exact 1.352e-03)")

    v, t = l_shape()
    vol = check_closed("l_shape", v, t)
    write_obj(p("l_shape.obj"), v, t, "L of legs 0.1 m, thickness 0.03 m (x-z plane), extruded 0.04 m in y; "
              "origin at the outer corner (make_meshes.py)")
    print(f"l_shape: {len(v)} vertices, {len(t)} triangles, volume {vol:.6e} m^3 (exact 2.04e-04)")


if __name__ == "__main__":
    main()
