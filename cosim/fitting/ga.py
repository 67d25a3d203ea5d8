"""Genetic (evolutionary) fitting of one pendulum model at one fill: best of several restarts.

The optimiser is SciPy's ``differential_evolution`` (an evolutionary algorithm; the seed used a
"genetic algorithm"): no new dependency, deterministic for a seed, bounds handled natively, and
its vectorised mode hands us a whole generation at once, which the batched C kernels evaluate
in one call per time step (:class:`cosim.fitting.loss.CaseBatch`). The linear-theory defaults
(:mod:`cosim.pendulum.defaults`) are a member of every restart's initial population, so a fit
is never worse than the physically based start. Restart ``i`` uses seed ``seed + i``; restarts
run in ``workers`` processes, and the result does not depend on how many. Each restart's best
point is then polished by bounded least squares on the loss's residuals (:func:`refine`), far
cheaper than SciPy's own L-BFGS-B polish with scalar evaluations.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution, least_squares

from cosim.common.errors import ParameterError
from cosim.dataset.store import CaseData
from cosim.fitting.loss import PENALTY, CaseBatch, Objective
from cosim.fitting.space import search_space
from cosim.pendulum.defaults import default_params
from cosim.pendulum.params import PendulumParams
from cosim.physics.tank import EllipticalTank


@dataclass(frozen=True)
class GASettings:
    """Optimiser settings (``popsize`` is per coordinate, as in SciPy)."""

    restarts: int = 8
    seed: int = 0
    popsize: int = 10
    maxiter: int = 150
    tol: float = 1e-4
    mutation: tuple[float, float] = (0.5, 1.0)
    recombination: float = 0.7
    polish: bool = True
    nsub: int = 2
    damping: str = "linear"
    """``linear`` (c per DOF), ``quadratic`` (c + d |q'| per DOF: a damping that grows with
    amplitude), ``breaking`` (and kb max(0, |q'| - wb) on top: one that sets in above an onset
    rate) or ``memory`` (and c raised by a breaking intensity with a memory: one that builds up
    under sustained sloshing), :mod:`cosim.pendulum.params`, :data:`cosim.fitting.space.DAMPINGS`."""
    weights: str = "case"
    """Case weights of the loss: ``case`` (all alike, the seed's) or ``dataset`` (each dataset
    fitted together weighs alike, :func:`cosim.fitting.loss.case_weights`)."""
    hardening: bool = False
    """Search the hardening ``kh`` too (a frequency that rises with the swing,
    :mod:`cosim.pendulum.params`)."""
    start: str = ""
    """A directory of an earlier ``slosh-cosim fit`` whose ``<kind>/fill_<NN>.yaml`` seeds each
    restart's initial population in place of the linear-theory defaults (a warm start, e.g. a
    richer damping law from the fit of a simpler one); empty: the defaults."""


@dataclass
class RestartResult:
    """One restart: final loss, coordinates, generations, evaluations, best loss per generation."""

    seed: int
    loss: float
    x: list[float]
    n_generations: int
    n_evals: int
    wall_s: float
    history: list[float] = field(default_factory=list)
    message: str = ""


@dataclass
class FitResult:
    """A model fitted at one fill.

    Attributes:
        kind, fill: model and fill; params: best parameter set; loss: its J (sum over cases);
        default_loss: J of the linear-theory defaults; restarts: every restart;
        case_losses: J_c per case and channel {case: {Fy, Fz, Mx}} of the best set.
    """

    kind: str
    fill: float
    params: PendulumParams
    loss: float
    default_loss: float
    restarts: list[RestartResult]
    case_losses: dict[str, dict[str, float]]
    names: tuple[str, ...]
    wall_s: float

    @property
    def restart_losses(self) -> list[float]:
        return [r.loss for r in self.restarts]


def fill_tag(fill: float) -> str:
    """Stem of a fit's parameter file at area ``fill`` [-]: ``fill_50`` for 0.5."""
    return f"fill_{round(fill * 100):d}" if abs(fill * 100 - round(fill * 100)) < 1e-6 else f"fill_{fill:g}"


def start_params(kind: str, tank: EllipticalTank, fill: float, start: str) -> PendulumParams:
    """The parameter set a fit's search starts from: ``<start>/<kind>/fill_<NN>.yaml`` (an
    earlier fit of ``kind`` at ``fill``), or the linear-theory defaults when ``start`` is empty."""
    if not start:
        return default_params(kind, tank, fill)
    from cosim.pendulum.params import params_from_dict
    from cosim.pendulum.params_file import ParamsFileError, read_params_file

    path = Path(start) / kind / f"{fill_tag(fill)}.yaml"
    try:
        values = read_params_file(path, "--start", kind, fill)
    except ParamsFileError as exc:
        raise ValueError(f"{exc} (--start takes the output directory of slosh-cosim fit with {kind} "
                         f"fitted at fill {fill:g})") from None
    return params_from_dict(kind, values, where=f"--start {path}: params.")


def _one_restart(kind: str, tank: EllipticalTank, fill: float, cases: list[CaseData], settings: GASettings,
                 i: int, report: bool = False) -> RestartResult:
    """One DE restart (seed ``settings.seed + i``); ``report``: a line on stderr every tenth of
    the generations (restarts run in worker processes: a restart can take minutes)."""
    t0 = time.perf_counter()
    space = search_space(kind, tank, fill, settings.damping, settings.hardening)
    batch = CaseBatch.build(cases, tank.liquid_mass_kg(fill) * tank.g_mps2, settings.nsub, settings.weights)
    obj = Objective(space, batch)
    x0 = space.coords(start_params(kind, tank, fill, settings.start))
    history: list[float] = []

    every = max(1, settings.maxiter // 10)

    def cb(intermediate_result):
        history.append(float(intermediate_result.fun))
        if report and len(history) % every == 0:
            print(f"fit {kind} fill {fill:g}: restart {i + 1}/{settings.restarts} generation "
                  f"{len(history)}/{settings.maxiter}, J = {history[-1]:.4g}", file=sys.stderr, flush=True)

    seed = settings.seed + i
    res = differential_evolution(obj, space.bounds, strategy="best1bin", maxiter=settings.maxiter,
                                 popsize=settings.popsize, tol=settings.tol, mutation=settings.mutation,
                                 recombination=settings.recombination, seed=seed, polish=False,
                                 init="latinhypercube", x0=x0, vectorized=True, updating="deferred",
                                 callback=cb)
    x = np.clip(res.x, *np.array(space.bounds).T)
    loss = float(obj(x))
    if settings.polish:
        xr = refine(obj, x)
        lr = float(obj(xr))
        if lr < loss:
            x, loss = xr, lr
    return RestartResult(seed, loss, [float(v) for v in x], int(res.nit), obj.n_evals,
                         time.perf_counter() - t0, history, str(res.message))


def refine(obj: Objective, x0: np.ndarray, max_nfev: int = 60) -> np.ndarray:
    """Bounded least-squares polish (trust-region reflective) of the GA's best point, on the
    residual vector of the loss; the finite-difference Jacobian is one batched simulation."""
    space, batch = obj.space, obj.batch
    lo, hi = np.array(space.bounds).T
    span = hi - lo

    def vec(x: np.ndarray) -> np.ndarray | None:
        return space.kernel_vector(np.clip(x, lo, hi))

    def fun(x: np.ndarray) -> np.ndarray:
        v = vec(x)
        if v is None:
            v0 = space.kernel_vector(x0)
            assert v0 is not None  # the start point is feasible
            return np.full(batch.residuals(space.kind, v0[None, :]).shape[1], math.sqrt(PENALTY))
        return batch.residuals(space.kind, v[None, :])[0]

    def jac(x: np.ndarray) -> np.ndarray:
        h = 1e-6 * span
        xs = []
        for i in range(x.size):
            xi = x.copy()
            # step inwards at an upper bound
            xi[i] = x[i] + h[i] if x[i] + h[i] <= hi[i] else x[i] - h[i]
            xs.append(xi)
        f0 = fun(x)
        vs = [vec(xi) for xi in xs]
        J = np.zeros((f0.size, x.size))
        good = [i for i, v in enumerate(vs) if v is not None]
        if good:
            R = batch.residuals(space.kind, np.array([vs[i] for i in good]))
            for row, i in enumerate(good):
                J[:, i] = (R[row] - f0) / (xs[i][i] - x[i])
        obj.n_evals += len(good) + 1
        return J

    if space.kernel_vector(x0) is None:
        return x0
    try:
        sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale=span, max_nfev=max_nfev,
                            xtol=1e-12, ftol=1e-12, gtol=1e-12)
    except (ValueError, np.linalg.LinAlgError):
        return x0
    return np.clip(sol.x, lo, hi)


def fit_model(kind: str, tank: EllipticalTank, fill: float, cases: list[CaseData], settings: GASettings = GASettings(),
              workers: int = 1, progress: Callable[[int, int], None] | None = None,
              generations: bool = False) -> FitResult:
    """Fit ``kind`` to ``cases`` (all at ``fill``): ``settings.restarts`` DE runs, best kept.

    Args:
        progress: called ``(restarts done, restarts)`` as restarts finish.
        generations: each restart also reports every tenth of its generations on stderr.
    """
    t0 = time.perf_counter()
    if any(abs(c.fill - fill) > 1e-9 for c in cases):
        raise ValueError(f"fit_model: every case must be at fill {fill}")
    space = search_space(kind, tank, fill, settings.damping, settings.hardening)
    start_params(kind, tank, fill, settings.start)  # a bad --start fails here, not in the workers
    runs: list[RestartResult] = []
    idx = list(range(settings.restarts))
    if workers > 1 and len(idx) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(idx))) as ex:
            futs = [ex.submit(_one_restart, kind, tank, fill, cases, settings, i, generations) for i in idx]
            for n, f in enumerate(futs):
                runs.append(f.result())
                if progress:
                    progress(n + 1, len(idx))
    else:
        for n, i in enumerate(idx):
            runs.append(_one_restart(kind, tank, fill, cases, settings, i, generations))
            if progress:
                progress(n + 1, len(idx))
    best = min(runs, key=lambda r: (r.loss, r.seed))
    if best.loss >= PENALTY:
        raise ParameterError(f"fit {kind} at fill {fill:g}", best.loss, "a finite loss (no restart found a "
                             "physical parameter set that simulates without diverging)")
    params = space.params(np.array(best.x))
    batch = CaseBatch.build(cases, tank.liquid_mass_kg(fill) * tank.g_mps2, settings.nsub, settings.weights)
    cl = batch.case_losses(kind, params.kernel_vector(tank, fill)[None, :])[0]
    per_case = {c.name: {ch: float(cl[j, k]) for k, ch in enumerate(("Fy", "Fz", "Mx"))} for j, c in enumerate(cases)}
    default = default_params(kind, tank, fill)
    d_loss = float(batch.losses(kind, default.kernel_vector(tank, fill)[None, :])[0])
    return FitResult(kind, fill, params, best.loss, d_loss, runs, per_case, space.names,
                     time.perf_counter() - t0)


def loss_of(kind: str, params: PendulumParams, tank: EllipticalTank, fill: float, cases: list[CaseData],
            nsub: int = 2) -> tuple[float, np.ndarray]:
    """(J, J_c per case and channel (C, 3)) of one parameter set on ``cases``."""
    batch = CaseBatch.build(cases, tank.liquid_mass_kg(fill) * tank.g_mps2, nsub)
    cl = batch.case_losses(kind, params.kernel_vector(tank, fill)[None, :])[0]
    J = float(cl.sum())
    return (J if math.isfinite(J) else PENALTY), cl
