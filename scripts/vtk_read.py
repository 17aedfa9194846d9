"""A small reader for the VTK XML files fsi-run writes (fsi/src/output.cpp), numpy only.

    import vtk_read
    d = vtk_read.read("out/NAME/fluid_000010.vtu")
    d.points            # (n, 3) float64, m
    d.point["pressure"] # (n,) or (n, k) arrays, by name
    d.cell["body"]      # cell data (.vtp body surfaces)
    d.polys             # list of index arrays, one per polygon (.vtp)
    frames = vtk_read.series("out/NAME/fluid.pvd")   # [(time, path), ...]

What it reads is exactly what the engine writes: little-endian data with UInt64 block headers,
either appended raw (`output.encoding` "raw", the default) or inline base64 ("base64"); types
Float64, Int64, Int32, UInt8. It is not a general VTK reader.
"""
import base64
import os
import re
import xml.etree.ElementTree as ET

import numpy as np

_DTYPES = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "UInt64": "<u8", "Int32": "<i4", "UInt8": "u1"}


class VtkData:
    def __init__(self):
        self.points = np.zeros((0, 3))
        self.point = {}
        self.cell = {}
        self.polys = []


def _block(raw, at):
    """One data block at byte offset `at`: UInt64 byte count, then the bytes."""
    n = int(np.frombuffer(raw, dtype="<u8", count=1, offset=at)[0])
    return raw[at + 8: at + 8 + n]


def read(path):
    with open(path, "rb") as f:
        blob = f.read()
    # Appended raw data follows '<AppendedData encoding="raw">' and a '_'; the XML before it
    # (with the closing tags added) is well formed.
    mark = blob.find(b"<AppendedData")
    if mark >= 0:
        start = blob.index(b"_", mark) + 1
        appended = blob[start:]
        xml = blob[:mark] + b"</VTKFile>"
    else:
        appended, xml = b"", blob
    header_type = re.search(rb'header_type="(\w+)"', blob[:400])
    if header_type and header_type.group(1) != b"UInt64":
        raise ValueError(f"{path}: header_type {header_type.group(1)} is not UInt64")
    root = ET.fromstring(xml)
    piece = root.find(".//Piece")
    if piece is None:
        raise ValueError(f"{path}: no Piece")

    def array(el):
        dtype = _DTYPES[el.get("type")]
        if el.get("format") == "appended":
            data = _block(appended, int(el.get("offset")))
        elif el.get("format") == "binary":
            data = _block(base64.b64decode("".join(el.text.split())), 0)
        else:
            raise ValueError(f"{path}: DataArray format {el.get('format')} is not read here")
        a = np.frombuffer(data, dtype=dtype)
        k = int(el.get("NumberOfComponents", "1"))
        return a.reshape(-1, k) if k > 1 else a

    d = VtkData()
    pts = piece.find("Points/DataArray")
    if pts is not None:
        d.points = array(pts).reshape(-1, 3)
    for el in piece.findall("PointData/DataArray"):
        d.point[el.get("Name")] = array(el)
    for el in piece.findall("CellData/DataArray"):
        d.cell[el.get("Name")] = array(el)
    polys = piece.find("Polys")
    if polys is not None:
        arrays = {el.get("Name"): array(el) for el in polys.findall("DataArray")}
        conn, off = arrays["connectivity"], arrays["offsets"]
        begin = np.concatenate([[0], off[:-1]])
        d.polys = [conn[b:e] for b, e in zip(begin, off)]
    return d


def series(pvd):
    """The (time, file path) entries of a .pvd collection, in time order."""
    root = ET.parse(pvd).getroot()
    base = os.path.dirname(pvd)
    out = [(float(ds.get("timestep")), os.path.join(base, ds.get("file"))) for ds in root.iter("DataSet")]
    return sorted(out)


def frame_at(pvd, t):
    """The (time, path) entry of a .pvd collection nearest to time t."""
    return min(series(pvd), key=lambda e: abs(e[0] - t))
