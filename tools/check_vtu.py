#!/usr/bin/env python3
"""Independent reader of a railvib .vtu (VTK XML unstructured grid) or .pvd (a collection of
them): parses it with the standard library only (xml.etree, base64, zlib, struct) and checks
the structure a VTK reader relies on.

DataArrays may be ASCII or inline binary (format="binary": base64 of the values, or, with the
file's compressor="vtkZLibDataCompressor", base64 of the UInt64/UInt32 header [blocks, block
size, last block size (0: full), compressed size of each block] followed by the base64 of the
zlib blocks). Every block must inflate to its stated size (zlib checks its Adler-32), so a
corrupted or truncated file is rejected.

Prints a JSON report (points, cells, cell types, field names, bounds, the largest value of each
point field; for a .pvd the time values and one report per data set) on stdout; exits 1 with
the problems on stderr.

Usage: check_vtu.py FILE.vtu|FILE.pvd
"""

import base64
import binascii
import json
import math
import struct
import sys
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path

TYPES = {
    "Float64": "d", "Float32": "f", "Int64": "q", "Int32": "i", "Int16": "h", "Int8": "b",
    "UInt64": "Q", "UInt32": "I", "UInt16": "H", "UInt8": "B",
}


class Bad(Exception):
    pass


def b64(text):
    try:
        return base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError) as e:
        raise Bad(f"invalid base64: {e}")


def decode_binary(text, header_type, compressed):
    """The raw bytes of a format="binary" DataArray."""
    text = "".join(text.split())
    hsize = 8 if header_type == "UInt64" else 4
    hfmt = "<Q" if hsize == 8 else "<I"
    if not compressed:
        # One base64 stream: the byte count, then the data.
        raw = b64(text)
        if len(raw) < hsize:
            raise Bad("binary array shorter than its header")
        (n,) = struct.unpack(hfmt, raw[:hsize])
        data = raw[hsize:hsize + n]
        if len(data) != n:
            raise Bad(f"binary array holds {len(data)} bytes, its header says {n}")
        return data
    # Compressed: the header is a base64 stream of its own; its first value is the block count.
    first = b64(text[:4 * math.ceil(hsize / 3)])[:hsize]
    if len(first) < hsize:
        raise Bad("compressed array shorter than its header")
    (nblocks,) = struct.unpack(hfmt, first)
    hbytes = hsize * (3 + nblocks)
    hlen = 4 * math.ceil(hbytes / 3)
    if nblocks > 1 << 40 or len(text) < hlen:
        raise Bad(f"compressed array header of {nblocks} blocks does not fit the array")
    header = struct.unpack("<" + hfmt[1] * (3 + nblocks), b64(text[:hlen])[:hbytes])
    _, block, last = header[:3]
    sizes = header[3:]
    data = b64(text[hlen:])
    if len(data) != sum(sizes):
        raise Bad(f"compressed array holds {len(data)} bytes, its header says {sum(sizes)}")
    out = bytearray()
    pos = 0
    for k, c in enumerate(sizes):
        want = last if (k == nblocks - 1 and last) else block
        try:
            part = zlib.decompress(data[pos:pos + c])
        except zlib.error as e:
            raise Bad(f"block {k} does not inflate: {e}")
        if len(part) != want:
            raise Bad(f"block {k} inflates to {len(part)} bytes, expected {want}")
        out += part
        pos += c
    return bytes(out)


def reader(root):
    header_type = root.get("header_type", "UInt32")
    compressor = root.get("compressor")
    if compressor not in (None, "vtkZLibDataCompressor"):
        raise Bad(f"unknown compressor {compressor}")
    if root.get("byte_order", "LittleEndian") != "LittleEndian":
        raise Bad("not little-endian")

    def values(arr, cast=float):
        fmt = arr.get("format", "ascii")
        if fmt == "ascii":
            try:
                return [cast(x) for x in (arr.text or "").split()]
            except ValueError as e:
                raise Bad(f"array {arr.get('Name')}: {e}")
        if fmt != "binary":
            raise Bad(f"array {arr.get('Name')}: format {fmt} not supported")
        code = TYPES.get(arr.get("type"))
        if code is None:
            raise Bad(f"array {arr.get('Name')}: type {arr.get('type')}")
        try:
            raw = decode_binary(arr.text or "", header_type, compressor is not None)
        except Bad as e:
            raise Bad(f"array {arr.get('Name') or arr.get('type')}: {e}")
        size = struct.calcsize(code)
        if len(raw) % size:
            raise Bad(f"array {arr.get('Name')}: {len(raw)} bytes are not whole {arr.get('type')} values")
        return [cast(x) for x in struct.unpack(f"<{len(raw) // size}{code}", raw)]

    return values


def check_vtu(path):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise Bad(f"not XML: {e}")
    problems = []
    if root.tag != "VTKFile" or root.get("type") != "UnstructuredGrid":
        problems.append(f"root {root.tag} type {root.get('type')}")
    values = reader(root)
    piece = root.find("UnstructuredGrid/Piece")
    if piece is None:
        raise Bad("no UnstructuredGrid/Piece")
    n_points = int(piece.get("NumberOfPoints"))
    n_cells = int(piece.get("NumberOfCells"))
    pts = values(piece.find("Points/DataArray"))
    if len(pts) != 3 * n_points:
        problems.append(f"{len(pts)} point coordinates for {n_points} points")
    if any(not math.isfinite(x) for x in pts):
        problems.append("a point coordinate is not finite")
    cells = {a.get("Name"): a for a in piece.find("Cells")}
    conn = values(cells["connectivity"], int)
    offsets = values(cells["offsets"], int)
    types = values(cells["types"], int)
    if len(offsets) != n_cells or len(types) != n_cells:
        problems.append("offsets/types length")
    if offsets and offsets[-1] != len(conn):
        problems.append("last offset != connectivity length")
    if any(t != 9 for t in types):
        problems.append("a cell is not VTK_QUAD")
    if conn and (min(conn) < 0 or max(conn) >= n_points):
        problems.append("connectivity out of range")
    if problems:
        raise Bad("; ".join(problems))
    # Every quad counter-clockwise (positive signed area).
    xy = [(pts[3 * i], pts[3 * i + 1]) for i in range(n_points)]
    for c in range(n_cells):
        q = conn[4 * c:4 * c + 4]
        a = sum(xy[q[k]][0] * xy[q[(k + 1) % 4]][1] - xy[q[(k + 1) % 4]][0] * xy[q[k]][1] for k in range(4))
        if a <= 0:
            problems.append(f"cell {c} is not counter-clockwise")
            break
    point_fields = {}
    for a in piece.find("PointData"):
        v = values(a)
        if len(v) != 3 * n_points:
            problems.append(f"point field {a.get('Name')} length {len(v)}")
        point_fields[a.get("Name")] = max((abs(x) for x in v), default=0.0)
    cell_fields = []
    for a in piece.find("CellData"):
        if len(values(a)) != n_cells:
            problems.append(f"cell field {a.get('Name')} length")
        cell_fields.append(a.get("Name"))
    formats = sorted({a.get("format", "ascii") for a in root.iter("DataArray")})
    return {
        "points": n_points,
        "cells": n_cells,
        "bounds": [min(p[0] for p in xy), max(p[0] for p in xy), min(p[1] for p in xy), max(p[1] for p in xy)],
        "point_fields_max_abs": point_fields,
        "cell_fields": cell_fields,
        "formats": formats,
        "compressor": root.get("compressor"),
        "problems": problems,
    }


def check_pvd(path):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise Bad(f"not XML: {e}")
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        raise Bad(f"root {root.tag} type {root.get('type')} is not a collection")
    sets = root.findall("Collection/DataSet")
    if not sets:
        raise Bad("the collection is empty")
    reports, times, problems = [], [], []
    for d in sets:
        f = d.get("file")
        t = float(d.get("timestep"))
        times.append(t)
        try:
            r = check_vtu(Path(path).parent / f)
        except (Bad, OSError) as e:
            problems.append(f"{f}: {e}")
            continue
        problems += [f"{f}: {p}" for p in r["problems"]]
        r["file"] = f
        reports.append(r)
    if times != sorted(times):
        problems.append("time values are not increasing")
    return {"datasets": len(sets), "timesteps": times, "files": reports, "problems": problems}


def main():
    path = sys.argv[1]
    try:
        report = check_pvd(path) if path.endswith(".pvd") else check_vtu(path)
    except (Bad, OSError, KeyError, TypeError, ValueError, AttributeError) as e:
        report = {"problems": [f"{type(e).__name__}: {e}"]}
    print(json.dumps(report))
    if report["problems"]:
        print("check_vtu:", "; ".join(report["problems"]), file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
