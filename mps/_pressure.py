"""Pressure-solver registry: each solves the SPD PPE system A p = b from a warm start.

A solver is a class; the simulation keeps one instance for the whole run, so a solver may carry
state from step to step (the AMG hierarchy).  Every solve is checked afterwards: the residual
reported is the *true* relative residual ||b - A p|| / ||b||, recomputed, so a solver cannot pass
off an unconverged answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import _kernels as K


@dataclass
class SolveResult:
    iterations: int
    residual: float
    converged: bool


PRESSURE_SOLVERS: dict[str, type] = {}


def register(name: str):
    def deco(cls: type) -> type:
        cls.name = name
        PRESSURE_SOLVERS[name] = cls
        return cls

    return deco


def _matrix(indptr, indices, data) -> sp.csr_matrix:
    n = len(indptr) - 1
    return sp.csr_matrix((data, indices, indptr), shape=(n, n))


@register("pcg_jacobi")
class JacobiCG:
    """Numba CG with a Jacobi preconditioner (threaded matvec and vector updates)."""

    def solve(self, indptr, indices, data, b, x, rtol, max_iterations) -> int:
        it, _ = K.pcg_jacobi(indptr, indices, data, b, x, rtol, max_iterations)
        return it


@register("scipy_cg")
class ScipyCG:
    """scipy.sparse.linalg.cg with a Jacobi preconditioner: the reference implementation."""

    def solve(self, indptr, indices, data, b, x, rtol, max_iterations) -> int:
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
class Direct:
    """Sparse LU (SuperLU): exact up to round-off; for tests and small cases."""

    def solve(self, indptr, indices, data, b, x, rtol, max_iterations) -> int:
        if len(b):
            x[:] = spla.spsolve(_matrix(indptr, indices, data).tocsc(), b)
        return 1


try:  # pyamg is an optional dependency: the AMG solver exists only where it is installed.
    import pyamg
except ImportError:  # pragma: no cover
    pyamg = None

if pyamg is not None:

    @register("amg_cg")
    class AMGCG:
        """CG preconditioned by a smoothed-aggregation AMG V-cycle (pyamg).

        The matrix changes a little each step while its size stays fixed, so the hierarchy is set
        up once and reused as a (still symmetric positive definite) preconditioner until the
        iterations double from those right after the set-up or ``max_age`` steps pass.
        """

        max_age = 40

        def __init__(self):
            self.ml = None
            self.shape = None
            self.age = 0
            self.fresh_iterations = None
            self.last_iterations = 0
            self.setups = 0

        def _stale(self, a) -> bool:
            if self.ml is None or a.shape != self.shape or self.age >= self.max_age:
                return True
            return self.last_iterations > 2 * self.fresh_iterations + 4

        def solve(self, indptr, indices, data, b, x, rtol, max_iterations) -> int:
            a = _matrix(indptr, indices, data)
            rebuilt = self._stale(a)
            if rebuilt:
                self.ml = pyamg.smoothed_aggregation_solver(a, symmetry="symmetric", max_coarse=300)
                self.shape, self.age = a.shape, 0
                self.setups += 1
            self.age += 1
            m = self.ml.aspreconditioner(cycle="V")
            count = [0]

            def cb(_):
                count[0] += 1

            sol, _ = spla.cg(a, b, x0=x, rtol=rtol, atol=0.0, maxiter=max_iterations, M=m, callback=cb)
            x[:] = sol
            self.last_iterations = count[0]
            if rebuilt:
                self.fresh_iterations = count[0]
            return count[0]


def make_solver(name: str):
    return PRESSURE_SOLVERS[name]()


def solve_pressure(solver, indptr, indices, data, b, x, rtol, max_iterations) -> SolveResult:
    """Run a solver (instance or registered name) in place on x and check its answer."""
    if isinstance(solver, str):
        solver = make_solver(solver)
    it = solver.solve(indptr, indices, data, b, x, rtol, max_iterations)
    res = K.relative_residual(indptr, indices, data, b, x) if len(b) else 0.0
    # The true residual may exceed the recurrence's by round-off: allow a factor 10 over rtol
    # (a solve that stalls is orders of magnitude above it).
    converged = bool(np.isfinite(res) and res <= 10.0 * rtol)
    return SolveResult(int(it), float(res), converged)
