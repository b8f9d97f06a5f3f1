"""homing-design: offline min-max design of the Fourier law's coefficients (Sections 2.2, 4.1).

For each weighting factor lambda it solves problem (22) on a Monte Carlo
sample of Omega,

    theta* = argmin_theta  max_{chi0 in sample}  J_Tot(std)(theta, chi0),
    J_Tot(std) = (1 - lambda) J_ISE / 5.1006e6 + lambda J_E / 5.3712e4

(REPRODUCTION.md: the paper's standardised sum with Table 2's denominators),
J_ISE and J_E the sums (20)-(21) over i = 0..n of sim_bridge.eval.batch, with the
saturation (17)/(26) applied by the batch evaluator. The sample is Section
4.1's chi0 = [R0 rand1, 0, 2 pi rand2, 0, 0, 0] around the recovery point,
from numpy's PCG64(seed) (with a constant current the problem is no longer
invariant under rotation, and the bearing of the start is sampled too).

Constraint (15): a theta that does not bring the vehicle within the arrival
radius (--arrival-radius, default 3 m; the paper does not give R_f) before
T_f from every sampled start is infeasible: the optimiser sees its worst-case
cost plus ``penalty * (1 + failures / M)``, and it is never returned as the
best (the best is the lowest worst case among feasible candidates). Two
optional margins tighten it: --latest-arrival S (arrive by t = S < T_f) and
--final-radius M (be within M of the point at T_f, a necessary condition for
(15)'s "remain there until T_f": the batch evaluator reports the final
distance, not the largest distance after arrival).

Optimisers: CMA-ES (package ``cma``, the default: it reached lower worst
cases per CPU-second than an elitist GA in benchmarks/bench_design.py) or the
elitist GA of the paper (``--optimiser ga``, population 200 by default). Both
are seeded; with a budget in evaluations or generations the result is a
function of the seed only. A time budget (--time-budget) makes the stopping
point, hence the result, depend on the machine's speed.

Start: cold from the Fourier projection of the reference law (35)-(36) with
Table 2's a0, Delta a, Delta psi (``--start reference``, the default) or from
zeros; warm from a row of an existing table (``--warm-start FILE``: the row
with the same lambda, else the nearest). In a sweep each lambda after the
first starts from the previous lambda's result (Section 4.1), unless
--no-chain.

Validation (--validation N, off by default): the worst case over 100 starts
understates the worst case over Omega. Every --validate-every generations, and
before a lambda ends, the incumbent is evaluated on N fresh starts (round k of
a validation sample seeded by --validation-seed and k); those where it breaks
the constraint, then those costlier than the sample's worst case, join the
design sample (--augment at a time), and the optimisation goes on over the
grown sample: a cutting-plane (scenario generation) treatment of the min-max.
The held-out starts of --heldout stay out of it.

Checkpoint: after every generation the whole state (sample, settings,
optimiser, finished lambdas) is written atomically to --checkpoint;
``--resume FILE`` continues where it stopped and ends with the same result as
an uninterrupted run with the same budget in evaluations.

The extended law (--rate-order, --surge-order, --hold; firmware_py.law.LawShape):
the same problem over the vector theta ++ phi ++ psi of a law that also reads the yaw rate and
the surge speed and is evaluated every --hold seconds; the batch kernels fly it exactly as the
service does (tests/unit/sim_bridge/eval/test_batch.py), and the table is schema homing-coefficients/3.

Output: a homing-coefficients/1 YAML (3 for the extended law; the service loads it unchanged) whose
rows carry their provenance, a JSON report, and with --plots DIR the Pareto
front and improvement factors (Fig. 5) and the control action against alpha
(Fig. 6) as PNG files (matplotlib, extra ``plot``).

The package, one job a module (this file: the tool's description and its public names):

    problem.py      the Monte Carlo sample, the cold start, the constraint, a population's costs
    optimisers.py   CMA-ES and the elitist GA behind ask/tell
    settings.py     DesignSettings: what defines a run, its checks and what follows from it
    loop.py         design(): the loop over lambdas and generations, validation, stop/restart
    checkpoint.py   the checkpoint file (atomic pickle; --resume)
    report.py       result records, scoring after the design, the coefficient table document
    plots.py        Figs. 5 and 6
    __main__.py     python -m sim_bridge.design

Its command line is sim_bridge.cli.design (homing-design); where the evaluations run
(in-process, local processes, Dask) is sim_bridge.eval.executors, which every tool shares.
"""

from sim_bridge.design.checkpoint import (
                                       CHECKPOINT_FORMAT,
                                       load_checkpoint,
                                       save_checkpoint,
)
from sim_bridge.design.loop import (
                                       LambdaState,
                                       design,
                                       design_sample,
                                       stop_or_go_on,
                                       validate_and_augment,
)
from sim_bridge.design.optimisers import CMAES, OPTIMISERS, ElitistGA, make_optimiser
from sim_bridge.design.plots import control_action, plot_figures
from sim_bridge.design.problem import (
                                       Costs,
                                       Problem,
                                       evaluate_population,
                                       feasibility_failures,
                                       monte_carlo_sample,
                                       reference_start,
                                       validation_round_seed,
)
from sim_bridge.design.report import (
                                       REPORT_FORMAT,
                                       augment_report,
                                       chi0w_record,
                                       evaluate_theta,
                                       table_document,
)
from sim_bridge.design.settings import DesignSettings

__all__ = [
    "CHECKPOINT_FORMAT", "load_checkpoint", "save_checkpoint",
    "LambdaState", "design", "design_sample", "stop_or_go_on", "validate_and_augment", "CMAES", "OPTIMISERS",
    "ElitistGA", "make_optimiser", "control_action", "plot_figures", "Costs", "Problem", "evaluate_population",
    "feasibility_failures", "monte_carlo_sample", "reference_start", "validation_round_seed", "REPORT_FORMAT",
    "augment_report", "chi0w_record", "evaluate_theta", "table_document", "DesignSettings",
]
