"""homing-design's records: each lambda's result, the designed and compared thetas scored
after the design (sample, held-out starts, chi_0w), and the homing-coefficients/1 document
with each row's provenance (and the battery policy's predictions)."""

from __future__ import annotations

import datetime
import math
from typing import TYPE_CHECKING, Sequence

import numpy as np

from firmware_py.coefficients import (
    ANGLE_CONVENTION,
    SCHEMA,
    SCHEMA_EXTENDED,
    load_table,
)
from firmware_py.law import LawShape
from firmware_py.model.costs import j_tot_std, standardised
from firmware_py.model.paper import CHI_0W
from sim_bridge.design.problem import monte_carlo_sample
from sim_bridge.design.settings import DesignSettings
from sim_bridge.eval.executors import Executor

if TYPE_CHECKING:
    from sim_bridge.design.loop import LambdaState

REPORT_FORMAT = "homing-design-report/1"


def coefficient_fields(vector: Sequence[float], shape: LawShape) -> dict:
    """A design vector as a table row's fields: theta, and rate_theta, surge_theta for the series the
    shape has (LawShape.split)."""
    theta, rate, surge = shape.split([float(v) for v in vector])
    return {"theta": theta, **({"rate_theta": rate} if rate else {}), **({"surge_theta": surge} if surge else {})}


def shape_fields(shape: LawShape) -> dict:
    """The schema-3 table fields of an extended law's shape (none for the paper's law)."""
    fields: dict = {}
    if shape.rate_order:
        fields["rate_series"] = {"order": shape.rate_order, "scale_radps": float(shape.rate_scale)}
    if shape.surge_order:
        fields["surge_series"] = {"order": shape.surge_order, "scale_mps": float(shape.surge_scale)}
    if shape.hold_s:
        fields["hold_s"] = float(shape.hold_s)
    return fields


def result_record(state: LambdaState, settings: DesignSettings, x0: np.ndarray) -> dict:
    """One lambda's result: the incumbent, its costs on ``x0`` (the design sample it was scored on,
    design_sample) and how the search went."""
    return {
        "lambda": state.lam, "theta": [float(v) for v in state.best_theta],
        "feasible": state.best_feasible,
        **costs_over_starts(state.lam, x0, *state.best_arrays, settings),
        "optimiser": state.optimiser.describe(), "optimiser_seed": settings.optimiser_seed(state.lam),
        "evaluations": state.evaluations, "generations": state.generations,
        "wall_s": round(state.wall_s, 3), "cpu_s": round(state.cpu_s, 3), "stop": state.stop,
        "start": state.start, "restarts": state.restarts, "history": state.history,
        "design_samples": int(len(x0)), "added_starts": len(state.added), "added": [list(a) for a in state.added],
        "validations": state.validations,
    }


def evaluate_theta(theta: Sequence[float], lam: float, x0: np.ndarray, settings: DesignSettings,
                   executor: Executor, shape: LawShape | None = None) -> dict:
    """Worst and mean J_Tot(std) (and its parts) of one vector over some starts; ``shape``: its law's
    (default: the design's)."""
    shape = settings.law_shape() if shape is None else shape
    a = executor.map_costs(np.atleast_2d(theta), x0, settings.scenario(), settings.lower, settings.upper, shape)
    return {"samples": int(len(x0)),
            **costs_over_starts(lam, x0, a.j_ise[0], a.j_e[0], a.t_reach_s[0], a.final_distance_m[0], settings)}


def costs_over_starts(lam: float, x0: np.ndarray, j_ise: np.ndarray, j_e: np.ndarray, t_reach: np.ndarray,
                      final_distance: np.ndarray, settings: DesignSettings) -> dict:
    """One theta's costs from the starts x0 (M, 6), each (M,): the worst and mean J_Tot(std) and their
    parts, the worst start, the constraint's failures, the latest arrival and the largest final distance."""
    tot = j_tot_std(j_ise, j_e, lam)
    k = int(np.argmax(tot))
    worst, mean = standardised(j_ise[k], j_e[k], lam), standardised(np.mean(j_ise), np.mean(j_e), lam)
    return {"worst_j_tot_std": float(tot[k]), "mean_j_tot_std": float(tot.mean()),
            "worst_start": [float(v) for v in x0[k]],
            "worst_j_ise_std": float(worst["j_ise_std"]), "worst_j_e_std": float(worst["j_e_std"]),
            "mean_j_ise_std": float(mean["j_ise_std"]), "mean_j_e_std": float(mean["j_e_std"]),
            "failures": settings.failures(t_reach, final_distance), "never_arrived": int(np.isnan(t_reach).sum()),
            "max_t_reach_s": None if np.isnan(t_reach).any() else float(np.max(t_reach)),
            "max_final_distance_m": float(np.max(final_distance))}


def chi0w_record(theta: Sequence[float], lam: float, settings: DesignSettings, executor: Executor,
                 shape: LawShape | None = None) -> dict:
    """Costs from the paper's worst start chi_0w (Table 3 and Fig. 5 are from there)."""
    start = np.array(CHI_0W, dtype=float)
    start[:2] += settings.target
    shape = settings.law_shape() if shape is None else shape
    a = executor.map_costs(np.atleast_2d(theta), start[None, :], settings.scenario(), settings.lower, settings.upper,
                           shape)
    std = {key: float(value) for key, value in standardised(a.j_ise[0, 0], a.j_e[0, 0], lam).items()}
    t = float(a.t_reach_s[0, 0])
    return {**std, "if_ise": 100 * (1 - std["j_ise_std"]), "if_e": 100 * (1 - std["j_e_std"]),
            "if_tot": 100 * (1 - std["j_tot_std"]), "t_reach_s": None if math.isnan(t) else t}


def augment_report(results: list[dict], settings: DesignSettings, executor: Executor, heldout: int = 0,
                   heldout_seed: int | None = None, compare: str | None = None) -> dict:
    """chi_0w costs, the held-out sample and the comparison table's rows, per lambda."""
    x0 = settings.sample()
    held = None
    if heldout:
        seed = settings.seed + 1 if heldout_seed is None else heldout_seed
        held = monte_carlo_sample(heldout, seed, settings.initial_radius, settings.target, settings.current)
    table = load_table(compare) if compare else None
    for r in results:
        r["chi0w"] = chi0w_record(r["theta"], r["lambda"], settings, executor)
        r["sample"] = evaluate_theta(r["theta"], r["lambda"], x0, settings, executor)  # without added starts
        if held is not None:
            r["heldout"] = evaluate_theta(r["theta"], r["lambda"], held, settings, executor)
        if table is not None:
            try:
                row = table.row(r["lambda"])
            except KeyError:
                continue
            vector, shape = table.vector(row.lam), table.shape
            c = {"table": compare, **coefficient_fields(vector, shape),
                 "sample": evaluate_theta(vector, r["lambda"], x0, settings, executor, shape),
                 "chi0w": chi0w_record(vector, r["lambda"], settings, executor, shape)}
            if held is not None:
                c["heldout"] = evaluate_theta(vector, r["lambda"], held, settings, executor, shape)
            r["compare"] = c
    return {"heldout_seed": (settings.seed + 1 if heldout_seed is None else heldout_seed) if heldout else None,
            "heldout_samples": heldout}


def table_document(results: list[dict], settings: DesignSettings, name: str, command: str) -> dict:
    """The homing-coefficients/1 document (firmware_py.coefficients parses it)."""
    today = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    optimiser = results[0]["optimiser"] if results else settings.optimiser
    rows = []
    for r in sorted(results, key=lambda r: r["lambda"]):
        rows.append({
            "lambda": r["lambda"],
            **coefficient_fields(r["theta"], settings.law_shape()),
            "provenance": {
                "lambda": r["lambda"], "seed": settings.seed, "sample_size": r.get("design_samples", settings.samples),
                "optimiser": r["optimiser"], "optimiser_seed": r["optimiser_seed"],
                "worst_case_j_tot_std": round(r["worst_j_tot_std"], 6),
                "mean_j_tot_std": round(r["mean_j_tot_std"], 6),
                "evaluations": r["evaluations"], "generations": r["generations"],
                "wall_s": round(r["wall_s"], 1), "stop": r["stop"],
                "start": {k: v for k, v in r["start"].items() if k != "theta"},
                **({"validation": {"size": settings.validation, "seed": settings.validation_seed_value(),
                                   "starts_added": r["added_starts"], "added": r["added"],
                                   "broken_at_end": r["validations"][-1]["broken"] if r["validations"] else None}}
                   if settings.validation else {}),
                "date": today, "scenario": settings.scenario_record(),
            },
        })
    shape = settings.law_shape()
    return {
        "schema": SCHEMA_EXTENDED if shape.extended else SCHEMA, "name": name, **shape_fields(shape),
        "provenance": {
            "source": "homing-design (sim_bridge.design): min-max of J_Tot(std) over a Monte Carlo sample of "
                      "Omega (Sections 2.2 and 4.1; REPRODUCTION.md for the cost)",
            "optimiser": optimiser,
            "cost": "max over the sample of (1 - lambda) J_ISE/5.1006e6 + lambda J_E/5.3712e4, sums (20)-(21) "
                    "over i = 0..n",
            "constraint": settings.constraint_text(),
            "sample": {"size": settings.samples, "seed": settings.seed, "generator": "numpy PCG64",
                       "initial_radius_m": settings.initial_radius,
                       "law": "chi0 = [R0 rand1, 0, 2 pi rand2, 0, 0, 0] about the target"},
            "command": command, "date": today,
        },
        "series_order": settings.order,
        "angle_convention": ANGLE_CONVENTION,
        "saturation": {"lower": float(settings.lower), "upper": float(settings.upper)},
        "scenario": settings.scenario_record(),
        "rows": rows,
    }


def add_predictions(document: dict, arrival_radius: float) -> list[str]:
    """sim_bridge.eval.predictions' battery-policy block per row; returns the rows it could not do."""
    from sim_bridge.eval.predictions import predict_row, prediction_record
    missing = []
    lower, upper = document["saturation"]["lower"], document["saturation"]["upper"]
    for row in document["rows"]:
        try:
            p = predict_row(row["theta"], lower, upper, arrival_radius, lam=row["lambda"])
        except RuntimeError as error:
            missing.append(str(error))
            continue
        row["prediction"] = prediction_record(p)
    document["predictions"] = {"method": "sim_bridge.eval.predictions.predict_row (see that module)",
                               "arrival_radius_m": arrival_radius,
                               "computed": datetime.date.today().isoformat()}
    return missing
