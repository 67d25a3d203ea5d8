"""The two dense linear-algebra routines the run path needs, in NumPy.

A run discretises a handful of small linear systems once (the smoother, the IMU's rate
filter, the modal liquid: matrices of 2 to 10 rows) and solves one 2 x 2 generalised
eigenproblem; importing ``scipy.linalg`` for that cost more than the rest of start-up's
numerics (0.4 s on a 2-core machine). Both are tested against SciPy to round-off
(``tests/test_linalg.py``); everything else (fitting, the modal solver) keeps using SciPy.
"""

from __future__ import annotations

import math

import numpy as np

_PADE13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
           129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0, 40840800.0,
           960960.0, 16380.0, 182.0, 1.0)
_THETA13 = 5.371920351148152
"""Degree-13 Pade coefficients and the 1-norm up to which they are accurate to round-off
(Higham 2005, "The scaling and squaring method for the matrix exponential revisited")."""


def expm(A: np.ndarray) -> np.ndarray:
    """Matrix exponential of a square matrix: scaling and squaring with the degree-13 Pade
    approximant (Higham 2005), accurate to round-off for any norm."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"expm: a square matrix is needed, got shape {A.shape}")
    n = A.shape[0]
    norm = float(np.abs(A).sum(axis=0).max()) if n else 0.0
    if not math.isfinite(norm):
        raise ValueError("expm: the matrix has non-finite entries")
    s = max(0, math.ceil(math.log2(norm / _THETA13))) if norm > _THETA13 else 0
    A = A / 2.0**s
    b = _PADE13
    eye = np.eye(n)
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * eye
    R = np.linalg.solve(V - U, V + U)
    for _ in range(s):
        R = R @ R
    return R


def eigh_generalised(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and eigenvectors (columns, ``V^T M V = I``) of the symmetric-
    definite problem ``K v = lambda M v`` (K symmetric, M symmetric positive definite), by
    Cholesky reduction to a standard symmetric problem."""
    L = np.linalg.cholesky(np.asarray(M, dtype=float))
    Li = np.linalg.inv(L)
    C = Li @ np.asarray(K, dtype=float) @ Li.T
    lam, Q = np.linalg.eigh(0.5 * (C + C.T))
    return lam, Li.T @ Q
