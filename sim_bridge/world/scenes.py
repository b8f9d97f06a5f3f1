"""The obstacle scenes of the avoidance study (docs/avoidance.md), built round one start: the recovery
point at (0, 0) and the zones placed so that they matter for that start (local frame, x north, y
east, m). Pure, seeded by the caller's random generator.

- ``pier``: a 4 m wide, 50 m long pier across the straight line, halfway home;
- ``breakwater``: the recovery point inside a round breakwater (radius 30-35 m) with a 30 m opening,
  facing a random way (often away from the start);
- ``boats``: five moored boats (circles of 4 m) between the start and the point, near the line;
- ``channel``: an inclusion fence 40 m wide along a channel that bends once between the start and
  the point.
"""

from __future__ import annotations

import math
import random

from firmware_py.fence import CircleZone, Fence, PolygonZone

SCENES = ("pier", "breakwater", "boats", "channel")
#: The breakwater's opening (m, along its inner rim) and walls (m).
OPENING_M = 30.0
BREAKWATER_INNER_M, BREAKWATER_OUTER_M = 30.0, 35.0
CHANNEL_WIDTH_M = 40.0


def _unit(x: float, y: float) -> tuple[float, float]:
    n = math.hypot(x, y)
    return x / n, y / n


def pier(start: tuple[float, float], rng: random.Random) -> Fence:
    ux, uy = _unit(*start)  # from the point towards the start
    d = math.hypot(*start)
    cx, cy = ux * 0.5 * d, uy * 0.5 * d
    px, py = -uy, ux  # across the line
    offset = rng.uniform(-15.0, 15.0)  # the line crosses the pier off its middle
    cx, cy = cx + px * offset, cy + py * offset
    half_l, half_w = 25.0, 2.0
    corners = [(cx + sx * half_l * px + sw * half_w * ux, cy + sx * half_l * py + sw * half_w * uy)
               for sx, sw in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return Fence(polygons=(PolygonZone(tuple(corners), False),))


def breakwater(start: tuple[float, float], rng: random.Random) -> Fence:
    facing = rng.uniform(0.0, 2.0 * math.pi)
    half = 0.5 * OPENING_M / BREAKWATER_INNER_M  # half the opening's angle
    n = 40
    arc = [facing + half + (2.0 * math.pi - 2.0 * half) * k / n for k in range(n + 1)]
    outer = [(BREAKWATER_OUTER_M * math.cos(a), BREAKWATER_OUTER_M * math.sin(a)) for a in arc]
    inner = [(BREAKWATER_INNER_M * math.cos(a), BREAKWATER_INNER_M * math.sin(a)) for a in reversed(arc)]
    return Fence(polygons=(PolygonZone(tuple(outer + inner), False),))


def boats(start: tuple[float, float], rng: random.Random) -> Fence:
    ux, uy = _unit(*start)
    d = math.hypot(*start)
    px, py = -uy, ux
    circles = []
    while len(circles) < 5:
        along, across = rng.uniform(0.25, 0.8) * d, rng.uniform(-12.0, 12.0)
        centre = (ux * along + px * across, uy * along + py * across)
        if all(math.hypot(centre[0] - c.centre[0], centre[1] - c.centre[1]) > 12.0 for c in circles):
            circles.append(CircleZone(centre, 4.0, False))
    return Fence(circles=tuple(circles))


def channel(start: tuple[float, float], rng: random.Random) -> Fence:
    ux, uy = _unit(*start)
    d = math.hypot(*start)
    px, py = -uy, ux
    bend = rng.choice((-1.0, 1.0)) * rng.uniform(20.0, 35.0)
    centre = [(-ux * 15.0, -uy * 15.0), (ux * 0.5 * d + px * bend, uy * 0.5 * d + py * bend),
              (ux * (d + 15.0), uy * (d + 15.0))]
    half = 0.5 * CHANNEL_WIDTH_M
    left, right = [], []
    for k, (x, y) in enumerate(centre):
        normals = []
        for a, b in ((k - 1, k), (k, k + 1)):
            if 0 <= a and b < len(centre):
                tx, ty = _unit(centre[b][0] - centre[a][0], centre[b][1] - centre[a][1])
                normals.append((-ty, tx))
        nx, ny = (sum(n[0] for n in normals), sum(n[1] for n in normals))
        nx, ny = _unit(nx, ny)
        scale = half / max(0.2, nx * normals[0][0] + ny * normals[0][1])  # a mitre join
        left.append((x + nx * scale, y + ny * scale))
        right.append((x - nx * scale, y - ny * scale))
    return Fence(polygons=(PolygonZone(tuple(left + list(reversed(right))), True),))


BUILDERS = {"pier": pier, "breakwater": breakwater, "boats": boats, "channel": channel}


def scene(name: str, start: tuple[float, float], rng: random.Random) -> Fence:
    """The zones of scene ``name`` for a start at ``start`` (m); ValueError for an unknown name."""
    if name not in BUILDERS:
        raise ValueError(f"unknown scene {name!r} (known: {', '.join(SCENES)})")
    return BUILDERS[name](start, rng)
