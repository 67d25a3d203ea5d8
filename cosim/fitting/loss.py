"""Loss (15) of a pendulum model against dataset cases, vectorised over parameter sets.

For case c and load channel j in (Fy, Fz, Mx), with the model's loads F and the reference
(CFD) loads F0 sampled at the dataset's times::

    J_c = sum_j mean_t ((F_j - F0_j) / s_cj)^2,      J = sum_c w_c J_c

with ``w_c = 1`` (the seed's loss: every case alike) or, fitting several datasets together with
``weights: dataset``, ``w_c = C / (G n_g)`` for a case of dataset g (G datasets, n_g of their
C cases at this fill): each dataset weighs alike, whatever its number of cases (No.2's 25 sines
would otherwise outweigh No.1's 5 steps five to one); with ``weights: NAME=F,NAME=F`` (every
dataset named, ``F > 0``) each dataset weighs in proportion to its factor,
``w_c = C F_g / (n_g sum_g F_g)`` (equal factors: ``dataset``). Reported per-case losses are
unweighted.

The seed's (15) divides by the time mean of F0_j and sums squares over the samples; here the
squares are averaged over the samples instead (the same minimiser for equal-length cases, and
cases of different lengths weigh alike). For sine excitation the time mean of Fy and Mx is
about zero, so (DESIGN section 4) the scale there is the RMS of F0_j. Scales never drop below
1e-6 of the liquid's weight. A non-physical parameter point or a diverging simulation gets the
loss ``PENALTY``.

Simulation: the model starts at rest (as the CFD does), inputs are linear between samples (as
the CFD's acceleration table is), classical RK4 with ``nsub`` sub-steps per sample interval.
All parameter sets x all cases run as one batch of the compiled kernels
(:class:`cosim.pendulum.kernels.Stepper`, one instance per set and case).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.dataset.store import CaseData
from cosim.fitting.space import SearchSpace
from cosim.pendulum.kernels import Stepper
from cosim.pendulum.models import PendulumModel, SloshModel, kernels_for

PENALTY = 1.0e6
CHANNELS = ("Fy", "Fz", "Mx")
WEIGHTS = ("case", "dataset")
"""The named weight rules; ``NAME=F,...`` (factors per dataset) is the third form."""


def dataset_factors(rule: str) -> dict[str, float]:
    """The factors of a ``NAME=F,NAME=F`` weight rule (``{}`` for ``case`` / ``dataset``)."""
    if rule in WEIGHTS:
        return {}
    out = {}
    for item in rule.split(","):
        name, eq, value = item.partition("=")
        try:
            f = float(value) if eq and name.strip() else math.nan
        except ValueError:
            f = math.nan
        if not (math.isfinite(f) and f > 0):
            raise ValueError(f"weights: got {rule!r}; allowed: case, dataset, or NAME=F,NAME=F (each dataset's "
                             "name and a factor F > 0)")
        out[name.strip()] = f
    return out


def case_weights(cases: list[CaseData], rule: str = "case", exact: bool = False) -> np.ndarray:
    """w_c of each case (module doc): ``case`` all 1; ``dataset`` or ``NAME=F,...`` by
    ``attrs["dataset"]`` (set by :func:`cosim.dataset.store.merge_datasets`), summing to the
    number of cases. ``exact``: every named dataset must have cases here (all the fit's cases:
    a misspelt name is an error; one fill's cases need not have every dataset)."""
    factors = dataset_factors(rule)
    if rule == "case":
        return np.ones(len(cases))
    groups = [str(c.attrs.get("dataset", "")) for c in cases]
    count = {g: groups.count(g) for g in set(groups)}
    if factors and set(count) == {""}:
        raise ValueError(f"weights: got {rule!r}; allowed: case (one dataset: weights by dataset need several "
                         "fitted together)")
    if factors and (set(count) - set(factors) or (exact and set(factors) - set(count))):
        raise ValueError(f"weights: got factors for {sorted(factors)}; allowed: one for each dataset fitted "
                         f"together, {sorted(count)}")
    factors = factors or dict.fromkeys(count, 1.0)
    total = sum(factors.values())
    return np.array([len(cases) * factors[g] / (count[g] * total) for g in groups])


def case_scales(case: CaseData, weight_N: float) -> np.ndarray:
    """Normalisation (s_Fy, s_Fz, s_Mx) of a case (see the module doc)."""
    F0 = case.loads
    s = np.abs(F0.mean(axis=0)) if case.kind == "step" else np.sqrt((F0**2).mean(axis=0))
    return np.maximum(s, 1e-6 * weight_N)


@dataclass
class CaseBatch:
    """Cases of one fill prepared for repeated loss evaluation.

    Attributes:
        cases: the cases; u: inputs (N, C, 5), padded by holding the last sample;
        ref: reference loads (N, C, 3); scale: (C, 3); mask: (N, C) 1 where a case has data;
        dt: sample interval [s]; nsub: RK4 sub-steps per interval; weight: w_c (C,) of the
        loss J (module doc).
    """

    cases: list[CaseData]
    u: np.ndarray
    ref: np.ndarray
    scale: np.ndarray
    mask: np.ndarray
    dt: float
    nsub: int
    weight: np.ndarray

    @classmethod
    def build(cls, cases: list[CaseData], weight_N: float, nsub: int = 2, weights: str = "case") -> CaseBatch:
        if not cases:
            raise ValueError("no cases to fit")
        rates = {round(c.rate_Hz, 6) for c in cases}
        if len(rates) != 1:
            raise ValueError(f"cases have different sample rates {sorted(rates)} Hz")
        n = max(c.t_s.size for c in cases)
        C = len(cases)
        u = np.zeros((n, C, 5))
        ref = np.zeros((n, C, 3))
        mask = np.zeros((n, C))
        for i, c in enumerate(cases):
            k = c.t_s.size
            u[:k, i], u[k:, i] = c.u, c.u[-1]
            ref[:k, i] = c.loads
            mask[:k, i] = 1.0
        scale = np.array([case_scales(c, weight_N) for c in cases])
        return cls(cases, u, ref, scale, mask, 1.0 / rates.pop(), nsub, case_weights(cases, weights))

    @property
    def n_cases(self) -> int:
        return len(self.cases)

    def simulate(self, kind: str, P: np.ndarray) -> np.ndarray:
        """Loads (N, S, C, 3) of S kernel parameter vectors ``P`` (S, n_params) on every case."""
        S, C = P.shape[0], self.n_cases
        kern = kernels_for(kind)
        st = Stepper(kern, np.repeat(P, C, axis=0), np.zeros((S * C, kern.state_size)), shared_inputs=False)
        out = np.empty((self.u.shape[0], S, C, 3))
        out[0] = kern.loads(np.repeat(P, C, axis=0), st.x, np.tile(self.u[0], (S, 1))).reshape(S, C, 3)
        for k in range(self.u.shape[0] - 1):
            out[k + 1] = st.step(np.tile(self.u[k], (S, 1)), np.tile(self.u[k + 1], (S, 1)), self.dt,
                                 self.nsub).reshape(S, C, 3)
        return out

    def _errors(self, kind: str, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normalised errors (N, S, C, 3), entries whose square is not finite set to
        ``sqrt(PENALTY)`` (a diverging set), and the sample weights (N, C) of the time means."""
        F = self.simulate(kind, P)
        with np.errstate(over="ignore", invalid="ignore"):
            e = (F - self.ref[:, None]) / self.scale[None, None]
            e = np.where(np.isfinite(e * e), e, np.sqrt(PENALTY))
        return e, self.mask / self.mask.sum(axis=0)

    def case_losses(self, kind: str, P: np.ndarray) -> np.ndarray:
        """J_c per channel (S, C, 3) for kernel vectors ``P`` (S, n_params), unweighted."""
        e, w = self._errors(kind, P)
        return np.einsum("ksej,ke->sej", e * e, w)

    def residuals(self, kind: str, P: np.ndarray) -> np.ndarray:
        """Weighted errors (S, M) whose squares sum to J (for least-squares refinement)."""
        e, w = self._errors(kind, P)
        w = w * self.weight[None, :]
        return (e * np.sqrt(w)[:, None, :, None]).transpose(1, 0, 2, 3).reshape(P.shape[0], -1)

    def losses(self, kind: str, P: np.ndarray) -> np.ndarray:
        """J per parameter vector (S,): the w_c-weighted sum of :meth:`case_losses`."""
        J = np.einsum("sej,e->s", self.case_losses(kind, P), self.weight)
        return np.minimum(np.where(np.isfinite(J), J, PENALTY), PENALTY)


class Objective:
    """The GA's objective over a :class:`SearchSpace`: coordinates (D,) or (D, S) -> J."""

    def __init__(self, space: SearchSpace, batch: CaseBatch) -> None:
        self.space, self.batch = space, batch
        self.n_evals = 0

    def kernel_vectors(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(valid mask (S,), kernel vectors of the valid points (V, n_params))."""
        vecs = [self.space.kernel_vector(x) for x in X]
        ok = np.array([v is not None for v in vecs])
        return ok, np.array([v for v in vecs if v is not None])

    def __call__(self, x: np.ndarray) -> np.ndarray | float:
        X = np.atleast_2d(np.asarray(x, float).T)  # scipy's vectorised form is (D, S)
        if np.ndim(x) == 1:
            X = np.asarray(x, float)[None, :]
        self.n_evals += X.shape[0]
        ok, P = self.kernel_vectors(X)
        J = np.full(X.shape[0], PENALTY)
        if P.size:
            J[ok] = self.batch.losses(self.space.kind, P)
        return float(J[0]) if np.ndim(x) == 1 else J


def model_loads(model: PendulumModel, case: CaseData, nsub: int = 2) -> np.ndarray:
    """Loads (N, 3) of one model on one case (the loss's simulation, for reports and plots)."""
    b = CaseBatch.build([case], 1.0, nsub)
    return b.simulate(model.kind, model.p[None, :])[:, 0, 0]


def any_model_loads(model: SloshModel, case: CaseData, nsub: int = 2) -> np.ndarray:
    """Loads (N, 3) of any :class:`cosim.pendulum.models.SloshModel` (e.g. the modal liquid,
    which has no generated kernel) on one case: from rest, inputs linear between samples, one
    ``model.step`` per sample interval (Python: for scoring, not for fitting); a pendulum with
    memory damping through its stepper (which keeps the memory), as the fit simulates it."""
    if isinstance(model, PendulumModel) and model.params.has_memory:
        return model_loads(model, case, nsub)
    x = model.rest_state()
    out = np.empty((case.t_s.size, 3))
    out[0] = model.loads(x, case.u[0])
    for k in range(case.t_s.size - 1):
        x = model.step(x, case.u[k], float(case.t_s[k + 1] - case.t_s[k]), case.u[k + 1], nsub)
        out[k + 1] = model.loads(x, case.u[k + 1])
    return out


def case_loss_of(model: SloshModel, case: CaseData, nsub: int = 2) -> np.ndarray:
    """J_c per channel (3,) of any sloshing model on one case (the loss of the module doc)."""
    e = (any_model_loads(model, case, nsub) - case.loads) / case_scales(case, model.liquid_mass_kg * model.tank.g_mps2)
    return np.mean(e * e, axis=0)
