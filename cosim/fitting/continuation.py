"""Per-fill fits on one branch, so that a model family can interpolate between them.

The genetic algorithm fits each fill on its own and may land on different solutions at
neighbouring fills (the TPSP fitted to dataset No.1 answers mode 1 with its trammel at 25-60 %
and with a stiff, heavily damped one at 75-90 %); a family (:mod:`cosim.pendulum.family`)
across such a jump is worse than either fit. Continuation: from the fill nearest the middle of
the fitted range outwards, each fill whose fit jumps away from its already accepted neighbour
(:func:`cosim.pendulum.family.branch_jumps`) is refitted locally (bounded least squares,
:func:`cosim.fitting.ga.refine`) from the neighbour's normalised coordinates mapped to this
fill, on this fill's cases of the dataset. The local fit replaces the global one for the
family when its error ``E = sqrt(J)`` is within ``ACCEPT`` of the global fit's; else the
global fit stays and the jump is reported. The per-fill fit files are never changed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.dataset.store import Dataset
from cosim.fitting.ga import loss_of, refine
from cosim.fitting.loss import CaseBatch, Objective
from cosim.fitting.space import search_space
from cosim.pendulum.family import branch_jumps, coordinates, params_at
from cosim.pendulum.params import PendulumParams

ACCEPT = 1.2
"""A continued fit is used when its E is at most this many times the global fit's E."""
ROUNDS = 3
"""Local least-squares rounds (each up to ``MAX_NFEV`` batched evaluations)."""
MAX_NFEV = 200


@dataclass(frozen=True)
class Continued:
    """One fill's member of the family: the params used and why.

    Attributes:
        fill: area fill ratio; params: the parameter set the family uses at this fill;
        continued: True when it is the local refit from the neighbour, False when the global fit;
        E_global / E_used: sqrt of the fit loss over this fill's cases of the dataset.
    """

    fill: float
    params: PendulumParams
    continued: bool
    E_global: float
    E_used: float


def continue_fits(kind: str, dataset: Dataset, fits: list[tuple[float, PendulumParams]],
                  case_names: dict[float, list[str]] | None = None) -> list[Continued]:
    """The fits ``(fill, params)`` (ascending fills) on one branch where the data allow
    (module docstring); every fill must have cases in ``dataset``. ``case_names``: per fill,
    the cases each fit was made on (its file's ``dataset.cases``); default the fill's steps,
    else all its cases."""
    tank = dataset.tank

    def _cases(dataset: Dataset, fill: float) -> list:
        names = (case_names or {}).get(fill)
        return [dataset.case(n) for n in names] if names else _default_cases(dataset, fill)

    fills = [f for f, _ in fits]
    by_fill = dict(fits)
    E_global = {f: math.sqrt(loss_of(kind, p, tank, f, _cases(dataset, f))[0]) for f, p in fits}
    mid = int(np.argmin(np.abs(np.array(fills) - 0.5 * (fills[0] + fills[-1]))))
    used: dict[float, Continued] = {fills[mid]: Continued(fills[mid], by_fill[fills[mid]], False,
                                                          E_global[fills[mid]], E_global[fills[mid]])}
    for order in (range(mid + 1, len(fills)), range(mid - 1, -1, -1)):
        prev = fills[mid]
        for i in order:
            f = fills[i]
            ref = used[prev].params
            c_prev, c_here = coordinates(ref, tank, prev), coordinates(by_fill[f], tank, f)
            names = list(c_prev)
            if not branch_jumps(kind, [prev, f], {n: [c_prev[n], c_here[n]] for n in names}):
                used[f] = Continued(f, by_fill[f], False, E_global[f], E_global[f])
            else:
                local = _local_fit(kind, dataset, f, params_at(kind, c_prev, tank, f, ref), _cases(dataset, f))
                E_local = math.sqrt(loss_of(kind, local, tank, f, _cases(dataset, f))[0]) if local else math.inf
                if E_local <= ACCEPT * E_global[f]:
                    used[f] = Continued(f, local, True, E_global[f], E_local)  # type: ignore[arg-type]
                else:
                    used[f] = Continued(f, by_fill[f], False, E_global[f], E_global[f])
            prev = f
    return [used[f] for f in fills]


def _default_cases(dataset: Dataset, fill: float) -> list:
    cases = [c for c in dataset.cases if abs(c.fill - fill) < 1e-9 and c.kind == "step"] or \
        [c for c in dataset.cases if abs(c.fill - fill) < 1e-9]
    if not cases:
        raise ValueError(f"{dataset.path}: no cases at fill {fill:g} to continue the fits on")
    return cases


def _local_fit(kind: str, dataset: Dataset, fill: float, start: PendulumParams, cases: list
               ) -> PendulumParams | None:
    from cosim.common.errors import ParameterError

    tank = dataset.tank
    # search the dampings the fits have
    damping = ("memory" if start.has_memory else
               "breaking" if any(getattr(start, n, 0.0) for n in ("kb1_1prad", "kb2_1prad")) else
               "quadratic" if any(getattr(start, n, 0.0) for n in ("d1_1prad", "d2_1prad")) else "linear")
    space = search_space(kind, tank, fill, damping, bool(getattr(start, "kh_1prad2", 0.0)))
    obj = Objective(space, CaseBatch.build(cases, tank.liquid_mass_kg(fill) * tank.g_mps2, 2))
    x = space.coords(start)
    try:
        for _ in range(ROUNDS):
            x = refine(obj, x, max_nfev=MAX_NFEV)
        return space.params(x)
    except ParameterError:
        return None
