"""What a coefficient table can do in a current, for a vehicle (homing-envelope,
sim_bridge.cli.envelope, prints and draws it). For each
set, start distance, current speed and the current's direction relative to the line of
sight (0 deg: flowing towards the point, a following current; 180 deg: a head current;
90 deg: across, to the right), the worst case over the initial headings of the time and
the energy to reach the arrival radius. Computed with the batch evaluator through the
design tool's executor (in-process, worker processes or Dask); printed as a table, drawn
as a polar plot (time to reach against the current's direction, one curve per speed),
and optionally written as JSON.
"""

from __future__ import annotations

import math

import numpy as np

from firmware_py.model.plant import Scenario
from sim_bridge.eval.predictions import V_F, current_vector, starts

DEFAULT_LAMBDAS = (0.05, 0.5, 0.95)
DEFAULT_DISTANCES_M = (50.0, 100.0)
DEFAULT_FRACTIONS = (0.5, 0.9)  # of v_f; still water is always included
DEFAULT_DIRECTIONS = 16
DEFAULT_HORIZON_S = 12_000.0


def envelope(table, vehicle, lambdas, distances, fractions, directions: int, headings: int, horizon_s: float,
             arrival_radius_m: float, executor) -> dict:
    """{"cells": [...]} with one cell per (lambda, distance, speed, direction): worst-case time and
    energy to reach over the headings (None: some heading does not arrive within the horizon)."""
    rows = [table.row(lam) for lam in lambdas]
    thetas = np.array([table.vector(lam) for lam in lambdas])  # each row's law as the table flies it
    x0 = starts(tuple(distances), headings)
    cells = []
    for fraction in (0.0, *fractions):
        for k in range(directions if fraction else 1):
            direction = 360.0 * k / directions
            speed = fraction * V_F
            along = speed * math.cos(math.radians(direction))
            across = speed * math.sin(math.radians(direction))
            scenario = Scenario.for_vehicle(vehicle, duration=horizon_s, reach_radius=arrival_radius_m,
                                            current=current_vector(along, across))
            costs = executor.map_costs(thetas, x0, scenario, table.lower, table.upper, table.shape)
            for p, row in enumerate(rows):
                t = costs.t_reach_s[p].reshape(len(distances), headings)
                e = costs.energy_to_reach_j[p].reshape(len(distances), headings)
                for i, distance in enumerate(distances):
                    arrived = not np.isnan(t[i]).any()
                    cells.append({"lambda": row.lam, "distance_m": distance, "current_fraction": fraction,
                                  "direction_deg": direction,
                                  "time_s": float(t[i].max()) if arrived else None,
                                  "energy_j": float(e[i].max()) if arrived else None})
    return {"cells": cells}


def table_text(result: dict, lambdas, distances, fractions, directions: int) -> str:
    """Markdown: one table per distance, a row per (lambda, speed), a column per direction;
    each cell 'time min / energy kJ' (never: did not arrive)."""
    cells = {(c["lambda"], c["distance_m"], c["current_fraction"], c["direction_deg"]): c for c in result["cells"]}
    shown = [360.0 * k / directions for k in range(directions)]
    lines = []
    for distance in distances:
        lines.append(f"From {distance:g} m: worst-case time to reach (min) / energy (kJ); current direction "
                     "relative to the line of sight (0 = towards the point, 180 = head current)")
        lines.append("")
        lines.append("| λ | current | " + " | ".join(f"{d:g}°" for d in shown) + " |")
        lines.append("|---|---|" + "---|" * len(shown))
        for lam in lambdas:
            lam = table_row_lambda(result, lam)
            for fraction in (0.0, *fractions):
                def fmt(direction):
                    cell = cells[(lam, distance, fraction, direction if fraction else 0.0)]
                    if cell["time_s"] is None:
                        return "never"
                    return f"{cell['time_s'] / 60:.1f} / {cell['energy_j'] / 1e3:.1f}"
                label = "still" if not fraction else f"{fraction:g} v_f"
                values = [fmt(d) for d in shown] if fraction else [fmt(0.0)] + [""] * (len(shown) - 1)
                lines.append(f"| {lam:g} | {label} | " + " | ".join(values) + " |")
        lines.append("")
    return "\n".join(lines)


def table_row_lambda(result: dict, lam: float) -> float:
    """The cell key for a requested lambda (the table's own float)."""
    return min({c["lambda"] for c in result["cells"]}, key=lambda v: abs(v - lam))


def plot(result: dict, path: str, lambdas, distance: float, fractions, directions: int, title: str) -> str | None:
    """Polar plot per lambda: time to reach (min) against the current's direction, one curve per
    speed, from ``distance``. None if matplotlib is not installed."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    cells = {(c["lambda"], c["distance_m"], c["current_fraction"], c["direction_deg"]): c for c in result["cells"]}
    angles = [360.0 * k / directions for k in range(directions)] + [0.0]
    fig, axes = plt.subplots(1, len(lambdas), subplot_kw={"projection": "polar"}, figsize=(4.2 * len(lambdas), 4.6))
    axes = np.atleast_1d(axes)
    longest = max((c["time_s"] for c in result["cells"] if c["distance_m"] == distance and c["time_s"] is not None),
                  default=1.0) / 60
    for ax, lam in zip(axes, lambdas):
        lam = table_row_lambda(result, lam)
        still = cells[(lam, distance, 0.0, 0.0)]["time_s"]
        theta = np.radians(angles)
        if still is not None:
            ax.plot(theta, [still / 60] * len(angles), "k--", label="still water")
        for fraction in fractions:
            times = [cells[(lam, distance, fraction, a)]["time_s"] for a in angles]
            ax.plot(theta, [np.nan if t is None else t / 60 for t in times], marker=".", label=f"{fraction:g} v_f")
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)  # clockwise: 90 deg is to the right of the line of sight
        ax.set_ylim(0.0, 1.05 * longest)  # one scale for every set
        ax.set_title(f"λ = {lam:g}: time to reach (min)", fontsize=10)
    axes[0].legend(loc="lower left", bbox_to_anchor=(-0.25, -0.2), fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
