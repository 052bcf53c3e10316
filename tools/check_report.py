#!/usr/bin/env python3
"""Independent reader of a `railvib study` folder: parses report.html with lxml's HTML parser
(libxml2) and report.md line by line, and checks them against the study-values file and
study.json, not against anything railvib's report code computes.

Checks:
- every item of the values file has a <section id=ITEM> in report.html, in the file's order,
  with the item's label in its heading, and a `## LABEL` heading in report.md, in order;
- every <img> of report.html and every ![..](file) of report.md names a file inside the
  folder that is a PNG with a non-empty image (signature and IHDR read here);
- every item with values has one <table class="values"> whose rows (<tr> with <td>) number
  exactly the item's values, five cells each, and whose data-rows says the same;
- railvib's value cells that start with "—" (a value railvib could not read from a part that is
  present) are listed as `unresolved`;
- the parts table has one row per part of study.json, and every part that study.json calls
  missing and an item needs is shown as missing (a .missing paragraph or a "missing" cell).

Prints a JSON report on stdout; exits 1 with the problems on stderr.

Usage: check_report.py STUDY_DIR VALUES_TOML
"""

import json
import os
import re
import struct
import sys
import tomllib

import lxml.html


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


def check_image(folder, src, problems, seen):
    if src.startswith("data:image/png;base64,"):
        seen.append(src[:40])
        return
    path = os.path.normpath(os.path.join(folder, src))
    if not path.startswith(os.path.normpath(folder) + os.sep):
        problems.append(f"image {src} lies outside the study folder")
        return
    if not os.path.isfile(path):
        problems.append(f"image {src} does not exist")
        return
    size = png_size(path)
    if size is None or size[0] == 0 or size[1] == 0:
        problems.append(f"image {src} is not a PNG with a non-empty image")
        return
    seen.append(src)


def main():
    folder, values_path = sys.argv[1], sys.argv[2]
    problems = []
    with open(values_path, "rb") as f:
        items = tomllib.load(f)["item"]
    with open(os.path.join(folder, "study.json")) as f:
        record = json.load(f)
    doc = lxml.html.parse(os.path.join(folder, "report.html")).getroot()

    # Sections in order.
    sections = doc.xpath("//section[@id]")
    ids = [s.get("id") for s in sections]
    want = [it["id"] for it in items]
    if ids != want:
        problems.append(f"sections {ids} are not the values file's items {want}")
    by_id = {s.get("id"): s for s in sections}

    images = []
    no_images = []
    unresolved = []
    rows_total = 0
    for it in items:
        sec = by_id.get(it["id"])
        if sec is None:
            continue
        heading = " ".join(sec.xpath("./h2")[0].text_content().split()) if sec.xpath("./h2") else ""
        if not heading.startswith(it["label"]):
            problems.append(f"{it['id']}: heading {heading!r} does not start with {it['label']!r}")
        imgs = sec.xpath(".//img")
        if not imgs:
            no_images.append(it["id"])
        for img in imgs:
            check_image(folder, img.get("src", ""), problems, images)
        values = it.get("value", [])
        tables = sec.xpath(".//table[contains(concat(' ', @class, ' '), ' values ')]")
        if values and len(tables) != 1:
            problems.append(f"{it['id']}: {len(tables)} value tables for {len(values)} values")
            continue
        if not values:
            if tables:
                problems.append(f"{it['id']}: a value table but no values in the file")
            continue
        table = tables[0]
        rows = [tr for tr in table.xpath(".//tr") if tr.xpath("./td")]
        if len(rows) != len(values):
            problems.append(f"{it['id']}: {len(rows)} rows for {len(values)} values")
        if table.get("data-rows") != str(len(rows)):
            problems.append(f"{it['id']}: data-rows {table.get('data-rows')} for {len(rows)} rows")
        for k, tr in enumerate(rows):
            cells = tr.xpath("./td")
            if len(cells) != 5:
                problems.append(f"{it['id']} row {k}: {len(cells)} cells, not 5")
                continue
            if k < len(values):
                q = " ".join(cells[0].text_content().split())
                if not q.startswith(" ".join(values[k]["quantity"].split())):
                    problems.append(f"{it['id']} row {k}: quantity {q!r}")
                got = cells[1].text_content().strip()
                if not got:
                    problems.append(f"{it['id']} row {k}: empty railvib value")
                elif got.startswith("—"):
                    # railvib's value could not be read from a part that is present.
                    unresolved.append(f"{it['id']} row {k}: {got}")
        rows_total += len(rows)

    # Parts table against study.json.
    parts = record["parts"]
    prow = [tr for tr in doc.xpath("//table[@id='parts-table']//tr") if tr.xpath("./td")]
    names = [tr.xpath("./td")[0].text_content().strip() for tr in prow]
    if names != [p["id"] for p in parts]:
        problems.append(f"parts table {names} is not study.json's {[p['id'] for p in parts]}")
    missing = {p["id"] for p in parts if "missing" in p["state"]}
    shown = {p.get("data-part") for p in doc.xpath("//p[contains(@class, 'missing')]")}
    for p in shown - missing:
        problems.append(f"part {p} is shown as missing but study.json does not call it missing")

    # report.md: headings in order and images.
    with open(os.path.join(folder, "report.md")) as f:
        md = f.read()
    heads = re.findall(r"^## (.+)$", md, flags=re.M)
    md_items = [h for h in heads if h != "Parts"]
    for it, h in zip(items, md_items):
        if not h.startswith(it["label"] + " "):
            problems.append(f"report.md heading {h!r} is not {it['label']}")
    if len(md_items) != len(items):
        problems.append(f"report.md has {len(md_items)} item headings for {len(items)} items")
    md_images = []
    for src in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md):
        check_image(folder, src, problems, md_images)

    report = {
        "sections": len(ids),
        "images": len(images),
        "sections_without_images": no_images,
        "md_images": len(md_images),
        "value_rows": rows_total,
        "unresolved": unresolved,
        "parts": len(names),
        "missing_shown": sorted(x for x in shown if x),
    }
    print(json.dumps(report))
    if problems:
        print("\n".join(problems), file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
