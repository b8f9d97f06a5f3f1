"""homing-design's figures: the Pareto front and improvement factors from chi_0w (Fig. 5) and
the control action against alpha (Fig. 6), as PNG files (matplotlib, extra ``plot``)."""

from __future__ import annotations

import math
import os
from typing import Sequence

import numpy as np

from firmware_py.law import fourier_series, saturate
from sim_bridge.design.report import coefficient_fields
from sim_bridge.design.settings import DesignSettings


def control_action(theta: Sequence[float], alpha: np.ndarray, lower: float, upper: float) -> np.ndarray:
    """Saturated h(alpha) of eq. (26) through firmware_py.law."""
    return np.array([saturate(fourier_series(float(a), theta), lower, upper) for a in alpha])


def plot_figures(results: list[dict], settings: DesignSettings, directory: str,
                 action_lambdas: Sequence[float] = (0.05, 0.5, 0.95), prefix: str = "") -> list[str]:
    """Fig. 5 (Pareto front at chi_0w and improvement factors) and Fig. 6 (action vs alpha)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(directory, exist_ok=True)
    rs = sorted(results, key=lambda r: r["lambda"])
    lams = [r["lambda"] for r in rs]
    written = []

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.4))
    ise = [r["chi0w"]["j_ise_std"] for r in rs]
    e = [r["chi0w"]["j_e_std"] for r in rs]
    ax.plot(ise, e, "o-", color="C0", label=r"designed, from $\chi_{0w}$")
    ax.plot([r["worst_j_ise_std"] for r in rs], [r["worst_j_e_std"] for r in rs], "s:", color="C0", alpha=0.6,
            mfc="none", label="designed, worst start of the sample")
    cmp_rows = [r for r in rs if "compare" in r]
    if cmp_rows:
        ax.plot([r["compare"]["chi0w"]["j_ise_std"] for r in cmp_rows],
                [r["compare"]["chi0w"]["j_e_std"] for r in cmp_rows], "^--", color="C3",
                label=r"Table B.8, from $\chi_{0w}$")
        ax.plot([r["compare"]["sample"]["worst_j_ise_std"] for r in cmp_rows],
                [r["compare"]["sample"]["worst_j_e_std"] for r in cmp_rows], "v:", color="C3", alpha=0.6,
                mfc="none", label="Table B.8, worst start of the sample")
    for r, x, y in zip(rs, ise, e):
        ax.annotate(f"{r['lambda']:g}", (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
    ax.set_xlabel(r"$J_{ISE(std)}$")
    ax.set_ylabel(r"$J_{E(std)}$")
    ax.set_title("(a) Pareto front")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    for key, label, colour in (("if_ise", "ISE", "C0"), ("if_e", "E", "C2"), ("if_tot", "Tot", "C1")):
        bx.plot(lams, [r["chi0w"][key] for r in rs], "o-", color=colour, label=f"$IF_{{{label}}}$ designed")
        if cmp_rows:
            bx.plot([r["lambda"] for r in cmp_rows], [r["compare"]["chi0w"][key] for r in cmp_rows], "--",
                    color=colour, alpha=0.6, label=f"$IF_{{{label}}}$ Table B.8")
    bx.set_xlabel(r"$\lambda$")
    bx.set_ylabel("improvement factor over the reference law (%)")
    bx.set_title(r"(b) improvement factors, from $\chi_{0w}$")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path = os.path.join(directory, f"{prefix}pareto.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written.append(path)

    chosen = [r for r in rs if any(abs(r["lambda"] - lam) < 1e-9 for lam in action_lambdas)] or \
        [rs[0], rs[len(rs) // 2], rs[-1]][: len(rs)]
    alpha = np.linspace(-math.pi, math.pi, 721)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for k, r in enumerate(chosen):
        colour = f"C{k}"
        main = coefficient_fields(r["theta"], settings.law_shape())["theta"]  # at r = u = 0 for an extended law
        ax.plot(alpha, control_action(main, alpha, settings.lower, settings.upper), color=colour,
                label=fr"designed $\lambda$ = {r['lambda']:g}")
        if "compare" in r:
            ax.plot(alpha, control_action(r["compare"]["theta"], alpha, settings.lower, settings.upper), "--",
                    color=colour, alpha=0.7, label=fr"Table B.8 $\lambda$ = {r['lambda']:g}")
    ax.set_xlabel(r"$\alpha$ (rad)")
    ax.set_ylabel(r"$a_p$")
    ax.set_title(r"Control action against $\alpha$ (Fig. 6)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(directory, f"{prefix}actions.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written.append(path)
    return written
