#!/usr/bin/env python3
"""Independent reader of a railvib .vtu (VTK XML unstructured grid, ASCII): parses it with the
standard library's XML parser and checks the structure a VTK reader relies on.

Prints a JSON report (points, cells, cell types, field names, bounds, the largest value of each
point field) on stdout; exits 1 with the problems on stderr.

Usage: check_vtu.py FILE.vtu
"""

import json
import sys
import xml.etree.ElementTree as ET


def values(arr, cast=float):
    return [cast(x) for x in arr.text.split()]


def main():
    root = ET.parse(sys.argv[1]).getroot()
    problems = []
    if root.tag != "VTKFile" or root.get("type") != "UnstructuredGrid":
        problems.append(f"root {root.tag} type {root.get('type')}")
    piece = root.find("UnstructuredGrid/Piece")
    n_points = int(piece.get("NumberOfPoints"))
    n_cells = int(piece.get("NumberOfCells"))
    pts = values(piece.find("Points/DataArray"))
    if len(pts) != 3 * n_points:
        problems.append(f"{len(pts)} point coordinates for {n_points} points")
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
    report = {
        "points": n_points,
        "cells": n_cells,
        "bounds": [min(p[0] for p in xy), max(p[0] for p in xy), min(p[1] for p in xy), max(p[1] for p in xy)],
        "point_fields_max_abs": point_fields,
        "cell_fields": cell_fields,
        "problems": problems,
    }
    print(json.dumps(report))
    if problems:
        print("check_vtu:", "; ".join(problems), file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
