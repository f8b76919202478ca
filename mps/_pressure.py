"""Pressure-solver registry: each solves the SPD PPE system A p = b from a warm start.

The system is a ``PPESystem``: A as its strict upper triangle (float32) and diagonal, as the
assembly writes it (``K.assemble_ppe``), its full CSR made on first use for the solvers and set-ups
that take the whole matrix.  A solver is a class; the simulation keeps one instance for the whole
run, so a solver may carry state from step to step (the AMG hierarchy).  Every solve is checked
afterwards: the residual
reported is the *true* relative residual ||b - A p|| / ||b||, recomputed, so a solver cannot pass
off an unconverged answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import kernels as K


@dataclass
class SolveResult:
    iterations: int
    residual: float
    converged: bool


class PPESystem:
    """A p = b with A symmetric, given by its strict upper triangle and diagonal ``upper`` =
    (u_ptr, u_idx, u_val, diag) (``K.assemble_ppe``'s; float32 couplings hold the assembly's exactly):
    the matrix products stream a third of a full float64 CSR's bytes.  ``csr`` (the full matrix,
    ``K.csr_from_upper``) is made once, when a solver or set-up first asks for it."""

    def __init__(self, upper, b: np.ndarray, csr=None):
        self.upper = upper
        self.b = b
        self._csr = csr
        self._partial = None

    @classmethod
    def from_csr(cls, indptr, indices, data, b) -> "PPESystem":
        """From a full symmetric CSR (tests, other assemblies)."""
        return cls(K.csr_upper(indptr, indices, data), b, (indptr, indices, data))

    @property
    def n(self) -> int:
        return len(self.b)

    @property
    def csr(self):
        """(indptr, indices, data), the full CSR."""
        if self._csr is None:
            self._csr = K.csr_from_upper(*self.upper)
        return self._csr

    def scipy(self) -> sp.csr_matrix:
        return _matrix(*self.csr)

    @property
    def product(self):
        """``upper`` with one partial row per numba thread: ``K.symmetric_matvec_dot``'s arguments."""
        if self._partial is None or self._partial.shape[0] != numba.get_num_threads():
            self._partial = np.empty((numba.get_num_threads(), self.n))
        return (*self.upper, self._partial)

    def relative_residual(self, x: np.ndarray) -> float:
        """||b - A x|| / ||b|| (``K.upper_relative_residual``)."""
        return K.upper_relative_residual(*self.product, self.b, x) if self.n else 0.0


PRESSURE_SOLVERS: dict[str, type] = {}  # name -> Solver subclass


def register(name: str):
    def deco(cls: type) -> type:
        cls.name = name
        PRESSURE_SOLVERS[name] = cls
        return cls

    return deco


def _matrix(indptr, indices, data) -> sp.csr_matrix:
    """scipy's CSR of the PPE system, on copies: scipy takes signed indices (the assembly's are
    unsigned, which numba indexes without a wrap-around test), and pyamg sorts a matrix's rows in
    place, which on shared data would scramble the caller's arrays."""
    n = len(indptr) - 1
    return sp.csr_matrix((data.copy(), indices.astype(np.int32), indptr.copy()), shape=(n, n))


def _scipy_cg(a, b, x, rtol, max_iterations, m) -> int:
    """scipy's CG in place on x with preconditioner m; returns the iterations."""
    count = [0]

    def cb(_):
        count[0] += 1

    sol, _ = spla.cg(a, b, x0=x, rtol=rtol, atol=0.0, maxiter=max_iterations, M=m, callback=cb)
    x[:] = sol
    return count[0]


class Solver:
    """The interface: ``solve`` works in place on x for a ``PPESystem`` and returns its iterations.
    ``pos`` (positions of the rows' particles) and ``d0`` are there for solvers that use geometry;
    ``reset`` forgets any set-up carried between steps (a no-op for stateless solvers)."""

    def solve(self, system: PPESystem, x, rtol, max_iterations, pos=None, d0=None) -> int:
        raise NotImplementedError

    def reset(self) -> None:
        pass

    def state(self) -> dict[str, np.ndarray]:
        """What a checkpoint must keep for the next solve to be the uninterrupted run's, bit for bit
        (nothing for a stateless solver)."""
        return {}

    def load_state(self, arrays: dict[str, np.ndarray]) -> None:
        pass


class ReusedSetup(Solver):
    """Book-keeping for a preconditioner set up once and reused over steps: the matrix changes a
    little each step while its size stays fixed, so a stale set-up is still a symmetric positive
    definite preconditioner and CG stays exact.  It is set up again when the size changes, after
    ``max_age`` solves, or once the iterations have grown: the mean of the last ``window`` solves
    above the mean of the first ``baseline`` solves after the set-up by more than ``growth`` of it
    plus one iteration.

    Why the growth rule: the matrix drifts as the water loads up, and a stale coarse matrix pays
    for it in iterations (measured: docs/notes/2026-12-docstring-measurements.md).
    """

    max_age = 25
    growth = 0.2
    window = 3
    baseline = 2

    def __init__(self):
        self.size = None
        self.age = 0
        self.since_setup: list[int] = []
        self.setups = 0

    def reset(self) -> None:
        self.size = None

    def iterations_have_grown(self) -> bool:
        h = self.since_setup
        if len(h) < self.baseline + self.window:
            return False
        base = sum(h[: self.baseline]) / self.baseline
        recent = sum(h[-self.window:]) / self.window
        return recent > (1.0 + self.growth) * base + 1.0

    def needs_setup(self, size: int) -> bool:
        return self.size != size or self.age >= self.max_age or self.iterations_have_grown()

    def set_up(self, size: int) -> None:
        self.size, self.age = size, 0
        self.setups += 1

    def record(self, iterations: int, fresh: bool) -> int:
        self.age += 1
        if fresh:
            self.since_setup = []
        self.since_setup.append(iterations)
        return iterations

    def state(self) -> dict[str, np.ndarray]:
        if self.size is None:
            return {}
        return {"size": np.array(self.size), "age": np.array(self.age), "setups": np.array(self.setups),
                "since_setup": np.array(self.since_setup, np.int64), **self.setup_state()}

    def load_state(self, arrays: dict[str, np.ndarray]) -> None:
        if "size" not in arrays:
            self.size = None
            return
        self.size, self.age, self.setups = int(arrays["size"]), int(arrays["age"]), int(arrays["setups"])
        self.since_setup = [int(i) for i in arrays["since_setup"]]
        self.load_setup_state(arrays)

    def setup_state(self) -> dict[str, np.ndarray]:
        """The set-up itself, as arrays (each solver's own)."""
        raise NotImplementedError

    def load_setup_state(self, arrays: dict[str, np.ndarray]) -> None:
        raise NotImplementedError


@register("pcg_jacobi")
class JacobiCG(Solver):
    """Numba CG with a Jacobi preconditioner (threaded matvec and vector updates)."""

    def solve(self, system, x, rtol, max_iterations, pos=None, d0=None) -> int:
        it, _ = K.pcg_jacobi(*system.csr, system.b, x, rtol, max_iterations)
        return it


@register("scipy_cg")
class ScipyCG(Solver):
    """scipy.sparse.linalg.cg with a Jacobi preconditioner: the reference implementation."""

    def solve(self, system, x, rtol, max_iterations, pos=None, d0=None) -> int:
        a = system.scipy()
        inv_d = 1.0 / a.diagonal()
        m = spla.LinearOperator(a.shape, matvec=lambda v: inv_d * v)
        return _scipy_cg(a, system.b, x, rtol, max_iterations, m)


@register("direct")
class Direct(Solver):
    """Sparse LU (SuperLU): exact up to round-off; for tests and small cases."""

    def solve(self, system, x, rtol, max_iterations, pos=None, d0=None) -> int:
        if system.n:
            x[:] = spla.spsolve(system.scipy().tocsc(), system.b)
        return 1


try:  # pyamg is an optional dependency: the AMG solver exists only where it is installed.
    import pyamg
except ImportError:  # pragma: no cover
    pyamg = None

if pyamg is not None:

    @register("amg_cg")
    class AMGCG(ReusedSetup):
        """CG preconditioned by a smoothed-aggregation AMG V-cycle (pyamg), hierarchy reused."""

        max_age = 40

        def _hierarchy(self, a):
            """pyamg's set-up draws a random start vector for its spectral radius estimate: drawn
            from a fixed seed (the caller's global random state put back), so that a set-up is
            the same in every run and can be rebuilt from its matrix on resume."""
            saved = np.random.get_state()
            try:
                np.random.seed(0)
                return pyamg.smoothed_aggregation_solver(a, symmetry="symmetric", max_coarse=300)
            finally:
                np.random.set_state(saved)

        def solve(self, system, x, rtol, max_iterations, pos=None, d0=None) -> int:
            a = system.scipy()
            fresh = self.needs_setup(a.shape[0])
            if fresh:
                self.matrix = tuple(v.copy() for v in system.csr)  # kept for the checkpoint
                self.ml = self._hierarchy(a)
                self.set_up(a.shape[0])
            it = _scipy_cg(a, system.b, x, rtol, max_iterations, self.ml.aspreconditioner(cycle="V"))
            return self.record(it, fresh)

        def setup_state(self) -> dict[str, np.ndarray]:
            return dict(zip(("indptr", "indices", "data"), self.matrix, strict=True))

        def load_setup_state(self, arrays: dict[str, np.ndarray]) -> None:
            self.matrix = tuple(arrays[k] for k in ("indptr", "indices", "data"))
            self.ml = self._hierarchy(_matrix(*self.matrix))


_NO_AGGREGATES = np.zeros(0, np.int64)

@register("pcg_two_level")
class TwoLevelCG(ReusedSetup):
    """CG with the additive two-level preconditioner M^-1 = D^-1 + P A_c^-1 P^T.

    P aggregates the unknowns by position into square cells of ``cells`` x ``cells`` particle
    spacings (piecewise constant); A_c = P^T A P (symmetric positive definite) is factorised by
    SuperLU in a symmetric minimum-degree ordering (far less fill than the default COLAMD) and
    reused over steps while the particles keep their aggregates (``ReusedSetup``; M stays SPD
    with a stale A_c, so CG stays exact).  The coarse correction removes the smooth error that
    Jacobi-CG needs O(sqrt N) iterations for; with 4 d0 aggregates the coarse factor stays small
    enough that its cost per unknown hardly grows with N (``make bench``).  The whole iteration,
    coarse triangular solves included, is one numba call (``K.pcg_two_level``).  Without
    positions it falls back to Jacobi-CG.
    """

    cells = 4
    omega = 0.0  # 0: additive cycle (one matrix product per iteration)

    def _setup(self, a, pos, d0, unknown):
        key = np.floor(pos / (self.cells * d0)).astype(np.int64)
        key = key[:, 0] * 1_000_003 + key[:, 1]
        agg = np.full(a.shape[0], -1, np.int64)
        _, inverse = np.unique(key[unknown], return_inverse=True)
        agg[unknown] = inverse
        self.agg, self.n_agg = agg, int(inverse.max()) + 1 if len(inverse) else 0
        if self.n_agg:
            # A_c = P^T A P (symmetric: its CSR arrays are its CSC ones).
            c_ptr, c_idx, c_val = K.coarse_matrix(a.indptr, a.indices, a.data, agg, self.n_agg)
            a_c = sp.csc_matrix((c_val, c_idx, c_ptr), shape=(self.n_agg, self.n_agg))
            # SPD: symmetric ordering, no pivoting (far less fill than the default COLAMD).
            lu = spla.splu(a_c, permc_spec="MMD_AT_PLUS_A",
                           diag_pivot_thresh=0.0, options={"SymmetricMode": True})
            lo, up = lu.L.tocsc(), lu.U.tocsc()
            lo.sort_indices()
            up.sort_indices()
            self.factors = (lo.indptr, lo.indices, lo.data, up.indptr, up.indices, up.data,
                            lu.perm_r.astype(np.int64), lu.perm_c.astype(np.int64))
        else:
            empty_i, empty_f = np.zeros(1, np.int32), np.zeros(0)
            self.factors = (empty_i, empty_i[:0], empty_f, empty_i, empty_i[:0], empty_f,
                            np.zeros(0, np.int64), np.zeros(0, np.int64))
        self.set_up(a.shape[0])

    def solve(self, system, x, rtol, max_iterations, pos=None, d0=None) -> int:
        if pos is None:
            return JacobiCG().solve(system, x, rtol, max_iterations)
        n = system.n
        if n == 0:
            return 0
        inv_diag, unknown, agg = np.empty(n), np.empty(n, np.bool_), np.empty(n, np.int64)
        fresh = self.needs_setup(n)
        # Identity rows (off the system) hold only 1; rows gone off the system leave the coarse space.
        u_ptr, u_idx, _, diag = system.upper
        K.upper_rows(u_ptr, u_idx, diag, self.agg if not fresh else _NO_AGGREGATES, inv_diag, unknown, agg)
        if fresh:
            self._setup(system.scipy(), pos, d0, unknown)
            agg = np.where(unknown, self.agg, -1)
        it = K.pcg_two_level(system.product, system.b, x, inv_diag, agg, self.n_agg, self.factors, self.omega,
                             rtol, max_iterations)
        return self.record(it, fresh)

    _FACTORS = ("l_ptr", "l_idx", "l_val", "u_ptr", "u_idx", "u_val", "perm_r", "perm_c")

    def setup_state(self) -> dict[str, np.ndarray]:
        return {"agg": self.agg, "n_agg": np.array(self.n_agg), **dict(zip(self._FACTORS, self.factors, strict=True))}

    def load_setup_state(self, arrays: dict[str, np.ndarray]) -> None:
        self.agg, self.n_agg = arrays["agg"], int(arrays["n_agg"])
        self.factors = tuple(arrays[k] for k in self._FACTORS)


@register("pcg_two_level_smoothed")
class SmoothedTwoLevelCG(TwoLevelCG):
    """CG preconditioned by the symmetric two-level cycle: a damped-Jacobi sweep (omega = 2/3), the
    exact coarse correction of the remaining residual, a second sweep (``K._two_level_precondition``;
    SPD for omega < 1 with any SPD coarse inverse).  About half the iterations of ``pcg_two_level``
    on 3 d0 aggregates, but three matrix products per iteration: faster where the matrix sits in
    cache, slower where it streams from memory (``make bench`` measures both)."""

    cells = 3
    omega = 2.0 / 3.0


def make_solver(name: str):
    return PRESSURE_SOLVERS[name]()


def solve_pressure(solver, system: PPESystem, x, rtol, max_iterations, pos=None, d0=None) -> SolveResult:
    """Run a solver (instance or registered name) in place on x and check its answer.

    ``pos`` (positions of the rows' particles) and ``d0`` go to solvers that use geometry."""
    if isinstance(solver, str):
        solver = make_solver(solver)
    it = solver.solve(system, x, rtol, max_iterations, pos=pos, d0=d0)
    res = system.relative_residual(x)
    # The true residual may exceed the recurrence's by round-off: allow a factor 10 over rtol
    # (a solve that stalls is orders of magnitude above it).
    converged = bool(np.isfinite(res) and res <= 10.0 * rtol)
    return SolveResult(int(it), float(res), converged)
