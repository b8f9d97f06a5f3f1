"""homing-design's optimisers behind one ask/tell interface: CMA-ES (package ``cma``) and the
paper's elitist GA, each seeded and picklable with its random stream (the checkpoint carries it)."""

from __future__ import annotations

import contextlib
import math

import numpy as np

OPTIMISERS = ("cmaes", "ga")
#: The GA's default population (the paper's) and the smallest it works with.
GA_POPULATION, MIN_GA_POPULATION = 200, 4


@contextlib.contextmanager
def _global_numpy_rng(holder):
    """cma draws from numpy's global RandomState: give it the optimiser's own
    stream (saved in the checkpoint) and leave the caller's untouched."""
    outer = np.random.get_state()
    if holder._rng_state is not None:
        np.random.set_state(holder._rng_state)
    try:
        yield
    finally:
        holder._rng_state = np.random.get_state()
        np.random.set_state(outer)


class _Normal:
    """cma's 'randn' option: standard normals from the optimiser's own stream
    (picklable, so a checkpoint carries it; numpy's global stream is not used)."""

    def __init__(self, seed: int):
        self.generator = np.random.Generator(np.random.PCG64(seed))

    def __call__(self, *shape):
        return self.generator.standard_normal(shape if shape else None)


class CMAES:
    """CMA-ES (Hansen's ``cma`` package) behind ask/tell; picklable with its random stream."""

    name = "cmaes"

    def __init__(self, x0: np.ndarray, sigma0: float, seed: int, popsize: int | None = None,
                 bound: float | None = None):
        try:
            import cma
        except ImportError:
            raise ImportError("the cmaes optimiser needs cma: pip install cma (extra 'design')") from None
        self.version = cma.__version__
        options = {"randn": _Normal(seed), "seed": math.nan, "verbose": -9, "verb_log": 0, "verb_disp": 0,
                   "maxiter": math.inf, "maxfevals": math.inf, "tolstagnation": math.inf}
        if popsize:
            options["popsize"] = int(popsize)
        if bound is not None:  # cma's boundary handling: every candidate it asks for is inside the box
            options["bounds"] = [-float(bound), float(bound)]
        # Anything in cma that still draws from numpy's global stream gets a
        # private one (saved in the checkpoint too); the caller's is left alone.
        self._rng_state = np.random.RandomState(seed % 2**32).get_state()
        with _global_numpy_rng(self):
            self.es = cma.CMAEvolutionStrategy(np.asarray(x0, dtype=float), float(sigma0), options)
        self.popsize = self.es.popsize

    def ask(self) -> np.ndarray:
        with _global_numpy_rng(self):
            return np.array(self.es.ask())

    def tell(self, thetas: np.ndarray, costs: np.ndarray) -> None:
        with _global_numpy_rng(self):
            self.es.tell(list(thetas), list(map(float, costs)))

    @property
    def batch_size(self) -> int:
        """Candidates in the next ask()."""
        return self.popsize

    def stop(self) -> str | None:
        reasons = {k: v for k, v in self.es.stop().items() if k not in ("maxfevals", "maxiter")}
        return ("cma:" + ",".join(sorted(reasons))) if reasons else None

    def describe(self) -> str:
        return f"CMA-ES (cma {self.version}, popsize {self.popsize})"


class ElitistGA:
    """A real-coded GA with elitism in the manner of the paper's (MATLAB-style):
    the best ``elite`` carried over unevaluated, then tournament selection, uniform
    ("scattered") crossover for ``crossover_fraction`` of the rest and Gaussian
    mutation whose scale shrinks linearly over ``generations_hint``."""

    name = "ga"

    def __init__(self, x0: np.ndarray, sigma0: float, seed: int, popsize: int | None = None,
                 elite_fraction: float = 0.05, crossover_fraction: float = 0.8, tournament: int = 2,
                 generations_hint: int = 1000, bound: float | None = None):
        self.popsize = int(popsize or GA_POPULATION)
        if self.popsize < MIN_GA_POPULATION:
            raise ValueError("the GA needs a population of at least 4")
        self.elite = max(1, int(round(elite_fraction * self.popsize)))
        self.crossover_fraction = crossover_fraction
        self.tournament = tournament
        self.generations_hint = max(1, int(generations_hint))
        self.sigma0 = float(sigma0)
        self.bound = bound
        self.rng = np.random.Generator(np.random.PCG64(seed))
        x0 = np.asarray(x0, dtype=float)
        first = x0 + self.sigma0 * self.rng.standard_normal((self.popsize, x0.size))
        first[0] = x0
        self._pending = self._clip(first)
        self.population: np.ndarray | None = None
        self.fitness: np.ndarray | None = None
        self.generation = 0

    def ask(self) -> np.ndarray:
        if self.population is None:
            return self._pending.copy()
        pop, fit = self.population, self.fitness
        n_children = self.popsize - self.elite
        n_cross = int(round(self.crossover_fraction * n_children))
        scale = self.sigma0 * max(0.02, 1.0 - self.generation / self.generations_hint)

        def pick(count: int) -> np.ndarray:
            entrants = self.rng.integers(0, len(pop), (count, self.tournament))
            return entrants[np.arange(count), np.argmin(fit[entrants], axis=1)]

        a, b = pop[pick(n_cross)], pop[pick(n_cross)]
        mask = self.rng.random(a.shape) < 0.5
        crossed = np.where(mask, a, b)
        parents = pop[pick(n_children - n_cross)]
        mutated = parents + scale * self.rng.standard_normal(parents.shape)
        self._pending = self._clip(np.vstack([crossed, mutated]))
        return self._pending.copy()

    def _clip(self, x: np.ndarray) -> np.ndarray:
        return x if self.bound is None else np.clip(x, -self.bound, self.bound)

    def tell(self, thetas: np.ndarray, costs: np.ndarray) -> None:
        costs = np.asarray(costs, dtype=float)
        if self.population is None:
            pop, fit = np.asarray(thetas, dtype=float), costs
        else:
            order = np.argsort(self.fitness, kind="stable")[: self.elite]
            pop = np.vstack([self.population[order], thetas])
            fit = np.concatenate([self.fitness[order], costs])
        self.population, self.fitness = pop, fit
        self.generation += 1

    @property
    def batch_size(self) -> int:
        """Candidates in the next ask() (the elite is not evaluated again)."""
        return self.popsize if self.population is None else self.popsize - self.elite

    def stop(self) -> str | None:
        return None

    def describe(self) -> str:
        return f"elitist GA (population {self.popsize}, elite {self.elite})"


def make_optimiser(name: str, x0: np.ndarray, sigma0: float, seed: int, popsize: int | None,
                   generations_hint: int = 1000, bound: float | None = None):
    if name == "cmaes":
        return CMAES(x0, sigma0, seed, popsize, bound)
    if name == "ga":
        return ElitistGA(x0, sigma0, seed, popsize, generations_hint=generations_hint, bound=bound)
    raise ValueError(f"optimiser must be one of {OPTIMISERS}, got {name!r}")
