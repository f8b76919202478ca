"""Pressure-solver registry: each solves the SPD PPE system A p = b from a warm start.

Every solver returns a :class:`SolveResult`; the residual reported is the *true* relative residual
||b - A p|| / ||b|| recomputed after the solve, so a solver cannot pass off an unconverged answer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import _kernels as K


@dataclass
class SolveResult:
    iterations: int
    residual: float
    converged: bool


SolverFn = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, int], int]
PRESSURE_SOLVERS: dict[str, SolverFn] = {}


def register(name: str):
    def deco(fn: SolverFn) -> SolverFn:
        PRESSURE_SOLVERS[name] = fn
        return fn

    return deco


@register("pcg_jacobi")
def _pcg_jacobi(indptr, indices, data, b, x, rtol, max_iterations) -> int:
    """Numba CG with a Jacobi preconditioner (threaded matvec and vector updates)."""
    it, _ = K.pcg_jacobi(indptr, indices, data, b, x, rtol, max_iterations)
    return it


def _matrix(indptr, indices, data) -> sp.csr_matrix:
    n = len(indptr) - 1
    return sp.csr_matrix((data, indices, indptr), shape=(n, n))


@register("scipy_cg")
def _scipy_cg(indptr, indices, data, b, x, rtol, max_iterations) -> int:
    """scipy.sparse.linalg.cg with a Jacobi preconditioner: the reference implementation."""
    a = _matrix(indptr, indices, data)
    inv_d = 1.0 / a.diagonal()
    m = spla.LinearOperator(a.shape, matvec=lambda v: inv_d * v)
    count = [0]

    def cb(_):
        count[0] += 1

    sol, _ = spla.cg(a, b, x0=x, rtol=rtol, atol=0.0, maxiter=max_iterations, M=m, callback=cb)
    x[:] = sol
    return count[0]


@register("direct")
def _direct(indptr, indices, data, b, x, rtol, max_iterations) -> int:
    """Sparse LU (SuperLU): exact up to round-off; for tests and small cases."""
    if len(b):
        x[:] = spla.spsolve(_matrix(indptr, indices, data).tocsc(), b)
    return 1


try:  # pyamg is an optional dependency: register the solver only where it is installed.
    import pyamg

    @register("pyamg_cg")
    def _pyamg_cg(indptr, indices, data, b, x, rtol, max_iterations) -> int:
        """CG preconditioned by one V-cycle of smoothed-aggregation AMG (pyamg), set up each solve."""
        a = _matrix(indptr, indices, data)
        ml = pyamg.smoothed_aggregation_solver(a, symmetry="symmetric", max_coarse=200)
        res: list[float] = []
        x[:] = ml.solve(b, x0=x, tol=rtol, maxiter=max_iterations, accel="cg", residuals=res)
        return max(len(res) - 1, 0)

except ImportError:  # pragma: no cover
    pass


def solve_pressure(name, indptr, indices, data, b, x, rtol, max_iterations) -> SolveResult:
    """Run the named solver in place on x and check its answer."""
    it = PRESSURE_SOLVERS[name](indptr, indices, data, b, x, rtol, max_iterations)
    res = K.relative_residual(indptr, indices, data, b, x) if len(b) else 0.0
    # The true residual may exceed the recurrence's by round-off: allow a factor 10 over rtol
    # (a solve that stalls is orders of magnitude above it).
    converged = bool(np.isfinite(res) and res <= 10.0 * rtol)
    return SolveResult(int(it), float(res), converged)
