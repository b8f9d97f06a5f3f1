"""The simulator's console scripts. Each command's module is imported here, so that a command run
without the extra it needs says so in one line (which extra, and the pip command) instead of a
traceback: the vehicle's install (``pip install .``) has the onboard service only."""

from __future__ import annotations

import importlib
import sys

#: The extra (pyproject.toml) that installs each optional top-level module.
EXTRAS = {"numpy": "sim", "numba": "fast", "cma": "design", "casadi": "mpc", "matplotlib": "plot", "dask": "dask",
          "distributed": "dask"}


def launch(prog: str, module: str, argv: list[str] | None = None) -> int:
    try:
        main = importlib.import_module(module).main
    except ModuleNotFoundError as error:
        extra = EXTRAS.get((error.name or "").split(".")[0])
        if extra is None:
            raise
        print(f"{prog}: needs {error.name}, which the {extra!r} extra installs: pip install 'auv-ftc-homing[{extra}]'",
              file=sys.stderr)
        return 2
    return main(argv)


def homing_eval() -> int:
    return launch("homing-eval", "sim_bridge.cli.eval")


def homing_sitl() -> int:
    return launch("homing-sitl", "sim_bridge.cli.sitl")


def homing_design() -> int:
    return launch("homing-design", "sim_bridge.cli.design")


def homing_envelope() -> int:
    return launch("homing-envelope", "sim_bridge.cli.envelope")


def homing_predictions() -> int:
    return launch("homing-predictions", "sim_bridge.cli.predictions")
