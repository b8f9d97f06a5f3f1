"""What a SITL run reports: its summary beside homing-eval's and the paper's
Table 4 row when there is one, and the progress line while it runs."""

from __future__ import annotations

from firmware_py.model.paper import CHI_0W, TABLE_4
from firmware_py.model.plant import Scenario
from firmware_py.side import Side
from sim_bridge.eval.records import collision_line


def table4_row(scenario: Scenario, lam: float) -> tuple[float, float, float] | None:
    """The paper's Table 4 row comparable with this run, if any (chi0w, the paper's set-up)."""
    if (tuple(scenario.x0) != CHI_0W or tuple(scenario.target) != (0.0, 0.0) or scenario.duration != 1600.0
            or scenario.dt != 0.1 or tuple(scenario.current) != (0.0, 0.0) or scenario.failed_side is not Side.STARBOARD
            or scenario.integrator != "euler"):
        return None
    for key, row in TABLE_4.items():
        if abs(key - lam) < 1e-9:
            return row
    return None


def format_summary(record: dict, scenario: Scenario, evaluated=None) -> str:
    """The outcome, beside homing-eval's and the paper's Table 4 row when there is one."""
    def minutes(t):
        return "never" if t is None else f"{t / 60:.2f} min"

    lam = record["lambda"]
    paper = table4_row(scenario, lam) if isinstance(lam, float) and record["completed"] else None
    columns = ["SITL (over UDP)"]
    if evaluated is not None:
        columns.append("homing-eval")
    if paper is not None:
        columns.append("paper Table 4")
    rows = [
        ("J_ISE, eq. (20) (m^2 s)", [f"{record['j_ise']:.4e}"]),
        ("J_E, eq. (21) (J)", [f"{record['j_e']:.4e}"]),
        (f"time to reach {scenario.reach_radius:g} m", [minutes(record["t_reach_s"])]),
        ("final distance", [f"{record['final_distance_m']:.2f} m"]),
    ]
    if evaluated is not None:
        rows[0][1].append(f"{evaluated.j_ise:.4e}")
        rows[1][1].append(f"{evaluated.j_e:.4e}")
        rows[2][1].append(minutes(evaluated.t_reach_s))
        rows[3][1].append(f"{evaluated.final_distance_m:.2f} m")
    if paper is not None:
        rows[0][1].append(f"{paper[1] / 10:.4e} (printed /10)")
        rows[1][1].append(f"{paper[2]:.4e}")
        rows[2][1].append(f"{paper[0]:.2f} min")
        rows[3][1].append("")
    width = max(len(k) for k, _ in rows)
    col = [max(len(c), *(len(r[1][k]) for r in rows)) for k, c in enumerate(columns)]
    shown = f"{lam:g}" if isinstance(lam, float) else f"{lam} (final {record['lambda_final']})"
    lines = [f"homing-sitl: {record['scenario_name']}, lambda = {shown}, {scenario.failed_side} thruster failed, "
             f"{record['mode']}" + (f" x{record['speed']:g}" if record["speed"] else "") + ", controller "
             f"{record['controller']}"]
    lines.append(f"{'':<{width}}  " + "  ".join(f"{c:<{col[k]}}" for k, c in enumerate(columns)))
    for key, values in rows:
        lines.append(f"{key:<{width}}  " + "  ".join(f"{v:<{col[k]}}" for k, v in enumerate(values)))
    if record["lambda_changes"] and not isinstance(lam, float):
        lines.append("lambda changes: " + ", ".join(f"{v:g} at {t:.0f} s" for t, v in record["lambda_changes"]))
    if record.get("current_estimates"):
        t, north, east, sigma = record["current_estimates"][-1]
        sea_n, sea_e = scenario.current
        lines.append(f"the controller's current estimate at {t:.0f} s: north {north * 100:+.1f}, east {east * 100:+.1f} "
                     f"cm/s (1-sigma {sigma * 100:.1f}); the sea's mean: north {sea_n * 100:+.1f}, east "
                     f"{sea_e * 100:+.1f} cm/s")
    if paper is None and tuple(scenario.x0) == CHI_0W:
        lines.append("(Table 4 has rows for lambda = 0.05, 0.50 and 0.95 of the paper's set-up only)")
    factor = record["real_time_factor"]
    lines.append(f"wall time {record['wall_s']:.2f} s ({factor:.0f}x real time), {record['steps']} steps, "
                 f"{record['replies_missed']} replies missed"
                 + (f", {record['lost_up']} + {record['lost_down']} packets dropped by --loss-up/--loss-down"
                    if record["lost_up"] or record["lost_down"] else "")
                 + (f", thrust cut by the command watchdog at {record['watchdog_steps']} steps"
                    if record["watchdog_steps"] else ""))
    if record["energy_left_j"] is not None:
        empty = record["battery_exhausted_s"]
        usable = record["scenario"].get("battery_energy_j")
        lines.append(f"battery: {record['battery_remaining_pct']:.1f} % left ({record['energy_left_j'] / 1e3:.1f} kJ"
                     + ("" if usable is None else f" of {usable / 1e3:.1f} kJ") + ")"
                     + ("" if empty is None else f", ran out at {empty:.1f} s"))
    if "collisions" in record:
        reported = record.get("fence_breaches_reported")
        lines.append("obstacles: " + collision_line(record)
                     + ("" if reported is None else f"; the controller reported {reported} fence breach(es)"))
    if not record["completed"]:
        lines.append("the run was interrupted: the costs cover what was flown")
    lines.append(f"run folder: {record['run_dir']}")
    lines.append(f"plot: {record['plot']}" if record["plot"] else "plot: none")
    for note in record["notes"]:
        lines.append(f"note: {note}")
    return "\n".join(line.rstrip() for line in lines)


def progress_line(t_s: float, duration_s: float, distance_m: float, lam, battery_pct: float, wall_s: float,
                  replies_missed: int) -> str:
    """The line homing-sitl prints while it runs (every 0.5 s of wall time)."""
    lam = f"{lam:.2f}" if isinstance(lam, float) else str(lam)
    speed = f"x{t_s / wall_s:.0f} real time" if wall_s > 0.05 else "starting"
    return (f"t {t_s:7.1f} s / {duration_s:g} s   distance {distance_m:7.2f} m   lambda {lam}   "
            f"battery {battery_pct:5.1f} %   {speed}   missed {replies_missed}")
