"""The run folder of homing-sitl: states.csv, mavlink.tlog, summary.json, trajectory.png (with the
obstacles' zones when there are any).

Default location: ./runs/<YYYYmmdd-HHMMSS>-<scenario>/ (option --run-dir).
The CSV is written once at the end from rows kept in memory (16,001 rows for
a 1600 s mission); the plot needs matplotlib (the ``plot`` extra) and is
skipped with a note when it is missing.
"""

from __future__ import annotations

import csv
import json
import math
import re
import time
from pathlib import Path
from typing import NamedTuple

from firmware_py.fence import Fence
from firmware_py.model.plant import Sample

#: One control period of the run: the plant's Sample (firmware_py.model.plant) and whether the
#: controller's command for it arrived (1/0).
Row = NamedTuple("Row", [*((name, float) for name in Sample._fields), ("reply", int)])


#: One CSV row per control period (SI units; commands are thruster references in [-100, 100],
#: % of full thrust); each header names its unit (CSV_HEADER), psi is wrapped to [-pi, pi].
CSV_COLUMNS = (
    "t_s", "x_m", "y_m", "psi_rad", "u_mps", "v_mps", "r_radps",
    "cmd_port", "cmd_stbd",  # the last command the plant holds (received, not yet timed out)
    "a_port", "a_stbd",  # what the thrusters were driven with (watchdog, failed side, battery applied)
    "power_w", "distance_m", "energy_used_j", "battery_pct",
    "current_n_mps", "current_e_mps",  # the sea's current (the truth; the controller is never told)
    "reply",  # 1 when this step's lockstep reply (or, in real time, any command) arrived
)
#: The CSV header of the Row fields whose names carry no unit.
CSV_HEADER = {"cmd_port": "cmd_port_pct", "cmd_stbd": "cmd_stbd_pct", "a_port": "a_port_pct",
              "a_stbd": "a_stbd_pct", "reply": "reply_flag"}

TLOG_NAME = "mavlink.tlog"
CSV_NAME = "states.csv"
PLOT_NAME = "trajectory.png"
SUMMARY_NAME = "summary.json"


def make_run_dir(base: str | Path | None, scenario_name: str) -> Path:
    """Create the run folder: ``base`` itself if given, else ./runs/<stamp>-<name>[-k]."""
    if base is not None:
        path = Path(base)
        path.mkdir(parents=True, exist_ok=True)
        return path
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", scenario_name) or "run"
    root = Path("runs")
    stamp = time.strftime("%Y%m%d-%H%M%S")
    for k in range(1000):
        path = root / (f"{stamp}-{safe}" if k == 0 else f"{stamp}-{safe}-{k}")
        try:
            path.mkdir(parents=True, exist_ok=False)
            return path
        except FileExistsError:
            continue
    raise RuntimeError(f"cannot create a run folder under {root}")


def write_csv(path: str | Path, rows: list[Row]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow([CSV_HEADER.get(name, name) for name in CSV_COLUMNS])
        for row in rows:
            values = (math.remainder(row.psi_rad, 2.0 * math.pi) if name == "psi_rad" else getattr(row, name)
                      for name in CSV_COLUMNS)
            writer.writerow([f"{v:.9g}" if isinstance(v, float) else v for v in values])


def read_csv(path: str | Path) -> list[dict[str, float]]:
    with open(path, newline="", encoding="utf-8") as stream:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]


def write_summary(path: str | Path, record: dict) -> None:
    with open(path, "w", encoding="utf-8") as stream:
        json.dump(record, stream, indent=2)
        stream.write("\n")


def _emptiest_corner(us: list[float], vs: list[float], size: float = 0.38) -> tuple[float, float, float, float]:
    """Inset bounds (axes fraction) in the corner with the fewest trajectory points."""
    u0, u1, v0, v1 = min(us), max(us), min(vs), max(vs)
    du, dv = (u1 - u0) or 1.0, (v1 - v0) or 1.0
    corners = {(0.02, 0.04): (0, 0), (0.60, 0.04): (1, 0), (0.02, 0.58): (0, 1), (0.60, 0.58): (1, 1)}
    def crowd(corner):
        cu, cv = corner
        count = 0
        for u, v in zip(us, vs):
            fu, fv = (u - u0) / du, (v - v0) / dv
            if (fu > 1 - size if cu else fu < size) and (fv > 1 - size if cv else fv < size):
                count += 1
        return count
    best = min(corners, key=lambda k: crowd(corners[k]))
    return (best[0], best[1], size, size)


def draw_zones(ax, zones: Fence) -> None:
    """The zones on an x-y axes drawn east right, north up: exclusion zones filled and hatched,
    inclusion zones outlined (dashed)."""
    from matplotlib.patches import Circle, Polygon

    def style(inclusion: bool, labelled: set) -> dict:
        label = "keep-in zone" if inclusion else "keep-out zone"
        common = {"label": None if label in labelled else label}
        labelled.add(label)
        if inclusion:
            return {**common, "fill": False, "edgecolor": "tab:green", "ls": "--", "lw": 1.2}
        return {**common, "facecolor": (0.84, 0.15, 0.16, 0.25), "edgecolor": "tab:red", "hatch": "//", "lw": 1.0}

    labelled: set = set()
    for polygon in zones.polygons:
        ax.add_patch(Polygon([(y, x) for x, y in polygon.vertices], closed=True,
                             **style(polygon.inclusion, labelled)))
    for circle in zones.circles:
        ax.add_patch(Circle((circle.centre[1], circle.centre[0]), circle.radius, **style(circle.inclusion, labelled)))
    points = [(y, x) for p in zones.polygons for x, y in p.vertices]
    points += [(c.centre[1] + s * c.radius, c.centre[0] + s * c.radius) for c in zones.circles for s in (-1, 1)]
    if points:  # patches do not move the data limits: the zones' extent does
        ax.update_datalim(points)
        ax.autoscale_view()


def plot_run(path: str | Path, rows: list[Row], target: tuple[float, float], reach_radius: float,
             title: str = "", zones: Fence | None = None) -> str | None:
    """x-y trajectory (recovery point, reach circle, the obstacles' zones if any), distance and
    thruster commands against time. Returns the PNG's path, or None without matplotlib."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    t = [r.t_s / 60.0 for r in rows]
    xs = [r.x_m for r in rows]
    ys = [r.y_m for r in rows]
    dist = [r.distance_m for r in rows]
    a_port = [r.a_port for r in rows]
    a_stbd = [r.a_stbd for r in rows]
    fig = plt.figure(figsize=(11, 6.2), dpi=110)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.05, 1.0))
    ax_xy = fig.add_subplot(grid[:, 0])
    # NED: x north (up on the page), y east (right).
    if zones is not None:
        draw_zones(ax_xy, zones)
    ax_xy.plot(ys, xs, lw=0.9, color="tab:blue", label="trajectory")
    if rows:
        ax_xy.plot(ys[0], xs[0], "o", color="tab:green", label="start")
        ax_xy.plot(ys[-1], xs[-1], "s", color="tab:blue", ms=4, label="end")
    ax_xy.plot(target[1], target[0], "*", color="tab:red", ms=12, label="recovery point")
    circle = [(target[1] + reach_radius * math.sin(2 * math.pi * k / 120),
               target[0] + reach_radius * math.cos(2 * math.pi * k / 120)) for k in range(121)]
    ax_xy.plot([c[0] for c in circle], [c[1] for c in circle], color="tab:red", lw=1.0,
               label=f"reach circle ({reach_radius:g} m)")
    # Inset: the last part of the run around the recovery point, where the reach circle is visible.
    zoom = max(4.0 * reach_radius, 5.0)
    inset = ax_xy.inset_axes(_emptiest_corner(ys + [target[1]], xs + [target[0]]))
    inset.plot(ys, xs, lw=0.6, color="tab:blue")
    inset.plot([c[0] for c in circle], [c[1] for c in circle], color="tab:red", lw=1.0)
    inset.plot(target[1], target[0], "*", color="tab:red", ms=8)
    inset.set_xlim(target[1] - zoom, target[1] + zoom)
    inset.set_ylim(target[0] - zoom, target[0] + zoom)
    inset.set_aspect("equal")
    inset.tick_params(labelsize=6)
    inset.set_title(f"\u00b1{zoom:g} m around the point", fontsize=7)
    ax_xy.set_xlabel("y, east (m)")
    ax_xy.set_ylabel("x, north (m)")
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.grid(True, alpha=0.3)
    ax_xy.legend(loc="best", fontsize=8)
    ax_d = fig.add_subplot(grid[0, 1])
    ax_d.plot(t, dist, lw=0.9, color="tab:blue")
    ax_d.axhline(reach_radius, color="tab:red", lw=0.8, ls="--", label="reach radius")
    reached = next((r.t_s for r in rows if r.distance_m < reach_radius), None)
    if reached is not None:
        ax_d.axvline(reached / 60.0, color="tab:green", lw=0.8, ls=":", label=f"reached at {reached / 60:.2f} min")
    ax_d.set_ylabel("distance to the point (m)")
    ax_d.grid(True, alpha=0.3)
    ax_d.legend(loc="upper right", fontsize=8)
    ax_a = fig.add_subplot(grid[1, 1], sharex=ax_d)
    ax_a.plot(t, a_port, lw=0.6, color="tab:orange", label="port")
    ax_a.plot(t, a_stbd, lw=0.6, color="tab:purple", label="starboard")
    ax_a.set_xlabel("time (min)")
    ax_a.set_ylabel("thruster command (% of full thrust)")
    ax_a.grid(True, alpha=0.3)
    ax_a.legend(loc="upper right", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return str(path)
