"""Polygons as WKT text (`POLYGON ((x y, ...))`), the form of a region's `op:polygonWKT`:
written with every coordinate exact, read back with the fault named."""

from __future__ import annotations

import re


def polygon_wkt(points) -> str:
    """`POLYGON ((x y, ...))` with the ring closed, coordinates written exactly (repr)."""
    pts = [tuple(p) for p in points]
    if pts and pts[0] != pts[-1]:
        pts.append(pts[0])
    return "POLYGON ((" + ", ".join(f"{float(x)!r} {float(y)!r}" for x, y in pts) + "))"


_POLYGON_RE = re.compile(r"^\s*POLYGON\s*\(\s*\((.*)\)\s*\)\s*$", re.IGNORECASE | re.DOTALL)


def parse_polygon_wkt(text: str) -> list[list[float]]:
    """The points of a WKT `POLYGON ((x y, ...))` (outer ring, closing point dropped); ValueError."""
    m = _POLYGON_RE.match(text)
    if not m or "(" in m.group(1) or ")" in m.group(1):
        raise ValueError("expected POLYGON ((x y, x y, ...)) with one ring")
    pts = []
    for item in m.group(1).split(","):
        parts = item.split()
        if len(parts) != 2:
            raise ValueError(f"expected a point 'x y', got {item.strip()!r}")
        try:
            pts.append([float(parts[0]), float(parts[1])])
        except ValueError:
            raise ValueError(f"not a number in point {item.strip()!r}") from None
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts.pop()
    return pts
