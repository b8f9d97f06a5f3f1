"""The costliest legal fences for the route search (firmware_py.route): each within the service's 250
items (firmware_py.geofence.MAX_FENCE_ITEMS), round the recovery point at (0, 0), local frame (x north,
y east, m). benchmarks/bench_route.py measures the search's slices and totals on them, and the tests
fly the ones that have no route.

- ``buoy_grid``: a 25 x 10 grid of 1 m buoys 10 m apart across the way home (250 circles);
- ``buoy_ring``: 48 buoys in a ring of 60 m round the point, gaps of 5.9 m (no route at a margin over
  about 3 m), and 40 strewn outside it (88 circles);
- ``narrow_harbour``: a C-shaped breakwater round the point (an 82-vertex polygon, radii 30 and 35 m)
  whose mouth is ``mouth_m`` wide, and 100 buoys strewn outside (182 items);
- ``stars``: five 50-vertex star polygons across the way home (250 vertices);
- ``star``: one 250-vertex star across the way home, radii 70 and 25 m (125 corners to bend round);
- ``mixed``: three 40-vertex stars, a 40-vertex keep-in polygon round everything and 90 buoys.
"""

from __future__ import annotations

import math
import random

from firmware_py.fence import CircleZone, Fence, PolygonZone

#: Where the vehicle starts on these fences (m): beyond them all, on the far side from the point.
START = (300.0, 20.0)


def buoy_grid() -> Fence:
    return Fence(circles=tuple(CircleZone((20.0 + 10.0 * i, -50.0 + 10.0 * j), 1.0, False)
                               for i in range(25) for j in range(10)))


def _strewn(rng: random.Random, count: int, inner_m: float, outer_m: float) -> list[CircleZone]:
    buoys = []
    while len(buoys) < count:
        r, a = rng.uniform(inner_m, outer_m), rng.uniform(0.0, 2.0 * math.pi)
        buoys.append(CircleZone((r * math.cos(a), r * math.sin(a)), rng.uniform(0.5, 2.0), False))
    return buoys


def buoy_ring(seed: int = 1) -> Fence:
    ring = [CircleZone((60.0 * math.cos(2 * math.pi * k / 48), 60.0 * math.sin(2 * math.pi * k / 48)), 1.0, False)
            for k in range(48)]
    return Fence(circles=tuple(ring + _strewn(random.Random(seed), 40, 80.0, 250.0)))


def harbour_wall(mouth_m: float, facing: float = 0.0, inner_m: float = 30.0, outer_m: float = 35.0,
                 segments: int = 40) -> PolygonZone:
    """A round breakwater of ``segments`` pieces round (0, 0) whose mouth, facing ``facing`` (rad), is a
    chord of ``mouth_m`` between the inner rim's two ends."""
    half = math.asin(min(1.0, 0.5 * mouth_m / inner_m))
    arc = [facing + half + (2.0 * math.pi - 2.0 * half) * k / segments for k in range(segments + 1)]
    outer = [(outer_m * math.cos(a), outer_m * math.sin(a)) for a in arc]
    inner = [(inner_m * math.cos(a), inner_m * math.sin(a)) for a in reversed(arc)]
    return PolygonZone(tuple(outer + inner), False)


def narrow_harbour(mouth_m: float = 12.0, seed: int = 1) -> Fence:
    return Fence(polygons=(harbour_wall(mouth_m, facing=math.pi),),
                 circles=tuple(_strewn(random.Random(seed), 100, 45.0, 250.0)))


def _star(cx: float, cy: float, radius: float, vertices: int, inclusion: bool = False,
          radii: tuple[float, float] = (1.0, 0.6)) -> PolygonZone:
    return PolygonZone(tuple((cx + radius * radii[k % 2] * math.cos(2 * math.pi * k / vertices),
                              cy + radius * radii[k % 2] * math.sin(2 * math.pi * k / vertices))
                             for k in range(vertices)), inclusion)


def stars() -> Fence:
    return Fence(polygons=tuple(_star(40.0 + 50.0 * k, (-1) ** k * 8.0, 18.0, 50) for k in range(5)))


def star() -> Fence:
    return Fence(polygons=(_star(150.0, 0.0, 70.0, 250, radii=(1.0, 25.0 / 70.0)),))


def mixed(seed: int = 1) -> Fence:
    keep_in = _star(150.0, 0.0, 400.0, 40, inclusion=True)
    return Fence(polygons=(keep_in, *(_star(60.0 + 70.0 * k, (-1) ** k * 10.0, 20.0, 40) for k in range(3))),
                 circles=tuple(_strewn(random.Random(seed), 90, 20.0, 230.0)))


#: name -> builder, for the benchmark.
COSTLY = {"buoy grid": buoy_grid, "buoy ring": buoy_ring, "narrow harbour": narrow_harbour, "stars": stars,
          "star": star, "mixed": mixed}
