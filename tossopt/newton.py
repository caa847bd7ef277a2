"""Newton's method on the KKT conditions with a known active set: the fast path for warm starts.

A neighbouring request's solution usually has the same active constraints. With those held as
equalities, the optimum is a root of the KKT conditions, which Newton's method reaches in two
or three steps. The result is accepted only if it is a true KKT point of the full problem:
every inactive constraint and bound holds, and every active inequality's multiplier has the
right sign. Otherwise the caller falls back to IPOPT.

Where a C compiler is, the Newton loop of one active set runs compiled (``newton_steps.c``, in
one library with the KKT functions it evaluates), step for step the Python loop's; the active-set
changes around it stay in Python.
"""

from __future__ import annotations

import ctypes
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from scipy.linalg.lapack import dgetrf as _dgetrf
from scipy.linalg.lapack import dgetrs as _dgetrs

from .codegen import CompiledFunction, CompiledLibrary

ACTIVE = 1e-9
"""A multiplier of the wrong sign beyond this makes its inequality leave the active set."""
REGULARISATION = 1e-8
SLACK = 1e-6
"""A constraint or bound within this of its bound in the warm start starts out active."""
CONTRACTION = 0.1
"""A factorisation of the KKT matrix is kept for the next steps (the chord method) while each
step shrinks the KKT residual at least this many times; otherwise the next step is Newton's."""
DIVERGENCE = 50.0
"""A quick try of Newton's method gives up once the KKT residual exceeds this many times its first value (or 1,
if that is smaller): from a start it can reach, the residual of these problems stays within a
few times its first value; from one it cannot, it grows by orders of magnitude in a few steps."""


_STEPS_SOURCE = Path(__file__).with_name("newton_steps.c")
"""The C twin of :meth:`KKTNewton._newton_steps`, compiled with the KKT functions it evaluates."""
_STATUS = {1: "diverged", 3: "singular KKT matrix", 5: "the KKT functions failed"}
"""Reasons of the compiled loop's failures (2, giving up, and 4, no convergence, are made below)."""


@functools.cache
def _lapack() -> tuple[int, int]:
    """Addresses of SciPy's dgetrf and dgetrs (the functions :mod:`scipy.linalg.lapack` wraps),
    for the compiled loop."""
    from scipy.linalg import cython_lapack

    name, pointer = ctypes.pythonapi.PyCapsule_GetName, ctypes.pythonapi.PyCapsule_GetPointer
    name.restype, name.argtypes = ctypes.c_char_p, [ctypes.py_object]
    pointer.restype, pointer.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
    capsules = cython_lapack.__pyx_capi__  # type: ignore[attr-defined]
    return tuple(int(pointer(capsules[f], name(capsules[f]))) for f in ("dgetrf", "dgetrs"))  # type: ignore[return-value]


_ARGTYPES: list[Any] = ([ctypes.c_void_p] * 4 + [ctypes.c_longlong, ctypes.c_void_p, ctypes.c_longlong]
                       + [ctypes.c_void_p] * 3 + [ctypes.c_longlong] * 2 + [ctypes.c_void_p] + [ctypes.c_longlong] * 2
                       + [ctypes.c_double, ctypes.c_int, ctypes.c_int] + [ctypes.c_double] * 3 + [ctypes.c_int]
                       + [ctypes.c_void_p] * 10)


@dataclass(frozen=True)
class NewtonResult:
    x: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    success: bool
    iterations: int
    reason: str


class KKTNewton:
    """Active-set Newton solver for an NLP ``{x, p, f, g}`` with bounds given per call."""

    def __init__(self, nlp: dict[str, ca.SX], name: str = "throw_kkt") -> None:
        x, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
        lam = ca.SX.sym("lam_g", g.numel())
        lagrangian = f + ca.dot(lam, g)
        hess, _ = ca.hessian(lagrangian, x)
        jac = ca.jacobian(g, x)
        # Only the structural nonzeros of the Jacobian and of the Hessian's upper triangle: the KKT
        # matrix is gathered from them by index (the rest point at a zero), so the compiled code
        # stores no zeros and no entry twice. One output: a single conversion per call (CasADi's
        # per-output overhead dominates).
        upper = ca.triu(hess)
        # ∇L = ∇f + Jᵀλ from the Jacobian's own entries: the right-hand side of a step without
        # gathering the Jacobian from the output.
        first_order = ca.vertcat(g, jac.nz[:], ca.gradient(f, x) + ca.mtimes(jac.T, lam))
        # Common subexpressions shared: a fifth fewer instructions, so less code to run and to cache.
        kkt = ca.Function(name, [x, p, lam], [ca.cse(ca.vertcat(first_order, upper.nz[:]))])
        # The constraints, their Jacobian and ∇L alone (a third of the instructions):
        # what a step with a factorization kept from an earlier iteration needs.
        first = ca.Function(name + "_first_order", [x, p, lam], [ca.cse(first_order)])
        # Both compiled into one library with the C twin of the Newton loop, which calls them.
        prologue = f"\n#define TOSSOPT_KKT {name}\n#define TOSSOPT_FIRST_ORDER {first.name()}\n"
        self._library = CompiledLibrary([kkt, first], name, extra_source=prologue + _STEPS_SOURCE.read_text())
        self._kkt = CompiledFunction(kkt, name, library=self._library)
        self._first_order = CompiledFunction(first, first.name(), library=self._library)
        self._sizes = [(f.sz_arg(), f.sz_res(), f.sz_iw(), f.sz_w()) for f in (kkt, first)]
        self._steps: tuple[Any, tuple[int, ...]] | None = None  # the compiled loop, its arrays' addresses
        self.compiled_loop = True
        """Run the Newton loop in compiled code once it is compiled (``False``: always in Python)."""
        self.n_x, self.n_g = x.numel(), g.numel()
        self._in = [np.zeros(self.n_x), np.zeros(p.numel()), np.zeros(self.n_g)]
        # The output, and one zero after it, which the structural zeros of the KKT matrix point at.
        self._buffer = np.zeros(kkt.nnz_out(0) + 1)
        n_jac = jac.nnz()
        cuts = np.cumsum([0, self.n_g, n_jac, self.n_x, upper.nnz()])
        self._g, self._grad_l = self._buffer[cuts[0]:cuts[1]], self._buffer[cuts[2]:cuts[3]]
        self._grad_at = int(cuts[2])
        self._out, self._out_first_order = self._buffer[:-1], self._buffer[:int(cuts[3])]
        zero = int(cuts[4])
        # Where each entry of the Jacobian (n_g, n_x) and the Hessian (n_x, n_x) sits in the buffer.
        self._jac_at = np.full((self.n_g, self.n_x), zero, dtype=np.intp)
        rows, cols = jac.sparsity().get_triplet()
        self._jac_at[rows, cols] = cuts[1] + np.arange(n_jac)
        self._hess_at = np.full((self.n_x, self.n_x), zero, dtype=np.intp)
        rows, cols = upper.sparsity().get_triplet()
        self._hess_at[rows, cols] = self._hess_at[cols, rows] = cuts[3] + np.arange(upper.nnz())
        self._indices: dict[tuple[bytes, bytes], np.ndarray] = {}  # recent KKT gathers (see _kkt_index)
        self._masks: dict[tuple[int, ...], tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]] = {}

    def wait_compiled(self, timeout: float | None = None) -> bool:
        return self._library.wait(timeout)

    def _compiled_steps(self) -> tuple[Any, tuple[int, ...]] | None:
        """The compiled Newton loop and the addresses of its work arrays, once compiled."""
        if not self.compiled_loop:
            return None
        if self._steps is None and self._library.cdll is not None:
            if max(max(size[:2]) for size in self._sizes) > 16:
                return None  # more arguments than the C loop passes
            function = self._library.cdll.tossopt_newton_steps
            function.argtypes, function.restype = _ARGTYPES, ctypes.c_int
            n = self.n_x + self.n_g
            iw = max(size[2] for size in self._sizes)
            w = max(size[3] for size in self._sizes)
            # Work arrays, the active rows' targets, the iterations and last residual it returns, and
            # the free variables followed by the active rows.
            self._work = (np.zeros(n * n), np.zeros(n, dtype=np.intc), np.zeros(n), np.zeros(n),
                          np.zeros(max(iw, 1), dtype=np.int64), np.zeros(max(w, 1)), np.zeros(self.n_g),
                          np.zeros(1, dtype=np.int64), np.zeros(1), np.zeros(n, dtype=np.int64))
            self._tables = (np.ascontiguousarray(self._hess_at, dtype=np.int64),
                            np.ascontiguousarray(self._jac_at, dtype=np.int64))
            self._steps = (function, (*(a.ctypes.data for a in self._in), self._buffer.ctypes.data,
                                      *(a.ctypes.data for a in self._work), *_lapack(),
                                      *(a.ctypes.data for a in self._tables)))
        return self._steps

    def _evaluate(self, x: np.ndarray, p: np.ndarray, lam: np.ndarray, *, hessian: bool = True
                  ) -> tuple[np.ndarray, np.ndarray]:
        """g and ∇L = ∇f + (∂g/∂x)ᵀλ at a point (views of the output buffer, valid until the next
        evaluation: each caller is done with one before it asks for the next); ∂g/∂x and ∇²L stay
        in the buffer for the KKT gathers. With ``hessian=False`` the Hessian is left as it was
        (stale) and only the rest is evaluated."""
        for buffer, value in zip(self._in, (x, p, lam)):
            buffer[:] = value
        if hessian:
            self._kkt.evaluate(self._in, self._out)
        else:
            self._first_order.evaluate(self._in, self._out_first_order)
        return self._g, self._grad_l

    def solve(self, x0: np.ndarray, lam_g0: np.ndarray, lam_x0: np.ndarray, p: np.ndarray,
              lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray,
              *, max_iter: int = 15, tol: float = 1e-9, max_changes: int = 6, chord: bool = True,
              give_up_diverging: bool = False) -> NewtonResult:
        """Refine a warm start; ``success`` only for a verified KKT point of the full problem.

        Newton's method runs on the warm start's active set. When it converges to a point that
        violates an inactive constraint, that constraint joins the active set; when an active
        inequality's multiplier has the wrong sign, it leaves; then Newton runs again, at most
        ``max_changes`` times (a primal–dual active-set method). ``chord``: keep a factorisation
        while it contracts (:data:`CONTRACTION`); ``give_up_diverging``: stop once the residual
        grows :data:`DIVERGENCE`-fold (a quick try; otherwise ``max_iter`` steps are taken).
        """
        equal_x, eq_g, ubx_over, lbx_under, ubg_over, lbg_under = self._bound_masks(lbx, ubx, lbg, ubg)
        x = np.clip(np.asarray(x0, float), lbx, ubx)
        # The active set: constraints and bounds the warm start sits on (an interior-point
        # solution's multipliers do not vanish exactly on inactive ones, so go by the slack).
        x_upper, x_lower = np.abs(x - ubx) < SLACK, np.abs(x - lbx) < SLACK
        fixed = equal_x | x_upper | x_lower
        upper_x = x_upper & ~x_lower
        x[fixed] = np.where(equal_x, lbx, np.where(upper_x, ubx, lbx))[fixed]
        g0 = self._evaluate(x, p, np.asarray(lam_g0, float), hessian=False)[0].copy()
        at_upper, at_lower = np.abs(g0 - ubg) < SLACK, np.abs(g0 - lbg) < SLACK
        act_g = eq_g | at_upper | at_lower
        upper_g = at_upper & ~at_lower | (at_upper & at_lower & (lam_g0 > 0))
        lam = np.where(act_g, lam_g0, 0.0)
        total = 0
        for _ in range(max_changes + 1):
            target_g = np.where(eq_g, lbg, np.where(upper_g, ubg, lbg))
            bound_x = np.where(equal_x, lbx, np.where(upper_x, ubx, lbx))
            if np.any(~np.isfinite(target_g[act_g])) or np.any(~np.isfinite(bound_x[fixed])):
                return NewtonResult(x, lam, lam_x0, False, total, "active set at an infinite bound")
            x[fixed] = bound_x[fixed]
            converged, lam, iters, reason, last = self._newton(x, p, lam, act_g, target_g, fixed, max_iter, tol,
                                                               chord=chord, give_up_diverging=give_up_diverging)
            total += iters
            if not converged:
                return NewtonResult(x, lam, lam_x0, False, total, reason)
            g, grad_l = last  # evaluated at the converged (x, lam)
            lam_x = np.zeros(self.n_x)
            lam_x[fixed] = -grad_l[fixed]
            # Constraints and bounds that the point violates join the active set ...
            over, under = g > ubg_over, g < lbg_under
            x_over, x_under = x > ubx_over, x < lbx_under
            # ... active inequalities whose multiplier has the wrong sign leave it.
            ineq = act_g & ~eq_g
            wrong_g = ineq & np.where(upper_g, lam < -ACTIVE, lam > ACTIVE)
            bounds_ineq = fixed & ~equal_x
            wrong_x = bounds_ineq & np.where(upper_x, lam_x < -ACTIVE, lam_x > ACTIVE)
            if not (over.any() or under.any() or x_over.any() or x_under.any() or wrong_g.any() or wrong_x.any()):
                stationarity = np.max(np.abs(grad_l[~fixed]), initial=0.0)
                if stationarity > 1e-7:
                    return NewtonResult(x, lam, lam_x, False, total, f"not stationary ({stationarity:.1e})")
                return NewtonResult(x, lam, lam_x, True, total, "converged")
            act_g = (act_g & ~wrong_g) | over | under
            upper_g = np.where(over, True, np.where(under, False, upper_g))
            lam = np.where(act_g, lam, 0.0)
            fixed = (fixed & ~wrong_x) | x_over | x_under
            upper_x = np.where(x_over, True, np.where(x_under, False, upper_x))
            x = np.clip(x, lbx, ubx)
        return NewtonResult(x, lam, lam_x0, False, total, "the active set kept changing")

    def _bound_masks(self, lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray
                     ) -> tuple[np.ndarray, ...]:
        """Which bounds are equalities (variables, constraints), and the bounds a solution may
        not pass (by 1e-12 for variables, 1e-9 for constraints): made once per set of bounds."""
        key = (id(lbx), id(ubx), id(lbg), id(ubg))
        entry = self._masks.get(key)
        if entry is None or any(a is not b for a, b in zip(entry[0], (lbx, ubx, lbg, ubg))):
            masks = (lbx == ubx, lbg == ubg, ubx + 1e-12, lbx - 1e-12, ubg + 1e-9, lbg - 1e-9)
            if len(self._masks) >= 8:
                self._masks.pop(next(iter(self._masks)))  # the oldest
            entry = self._masks[key] = ((lbx, ubx, lbg, ubg), masks)  # the bounds kept: their ids stay theirs
        return entry[1]

    def _kkt_index(self, free: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Indices into the output buffer of the KKT matrix over the free variables ``free`` and the
        active constraint rows ``rows`` (structural zeros point at the zero after the output)."""
        key = (free.tobytes(), rows.tobytes())
        if key in self._indices:  # neighbouring requests mostly share their active set
            return self._indices[key]
        n_f, n = free.size, free.size + rows.size
        index = np.full((n, n), self._buffer.size - 1, dtype=np.intp)
        index[:n_f, :n_f] = self._hess_at[np.ix_(free, free)]
        index[n_f:, :n_f] = self._jac_at[np.ix_(rows, free)]  # J_a
        index[:n_f, n_f:] = index[n_f:, :n_f].T  # J_aᵀ
        index.setflags(write=False)
        if len(self._indices) >= 16:
            self._indices.pop(next(iter(self._indices)))  # the oldest
        self._indices[key] = index
        return index

    def _newton(self, x: np.ndarray, p: np.ndarray, lam: np.ndarray, act_g: np.ndarray, target_g: np.ndarray,
                fixed: np.ndarray, max_iter: int, tol: float, *, chord: bool = True, give_up_diverging: bool = False
                ) -> tuple[bool, np.ndarray, int, str, tuple[np.ndarray, np.ndarray]]:
        """Newton on the KKT system of one active set; updates ``x`` in place. Returns (converged,
        multipliers, iterations, reason, the last evaluation's g and ∇L)."""
        with np.errstate(over="ignore", invalid="ignore"):  # a diverging step is caught in the loop
            return self._newton_steps(x, p, lam.copy(), act_g, target_g, fixed, max_iter, tol, chord,
                                      give_up_diverging)

    def _newton_steps(self, x: np.ndarray, p: np.ndarray, lam: np.ndarray, act_g: np.ndarray,
                      target_g: np.ndarray, fixed: np.ndarray, max_iter: int, tol: float, chord: bool,
                      give_up_diverging: bool) -> tuple[bool, np.ndarray, int, str, tuple[np.ndarray, np.ndarray]]:
        """The loop of :meth:`_newton`; ``lam`` is its own copy (zero on the inactive rows, which
        it stays), updated in place."""
        free_idx, rows = np.flatnonzero(~fixed), np.flatnonzero(act_g)
        n_f = free_idx.size
        steps = self._compiled_steps()
        if steps is not None:
            compiled = self._compiled_newton(steps, x, p, lam, free_idx, rows, target_g[rows], max_iter, tol, chord,
                                             give_up_diverging, evaluated=False)
            if compiled is not None:
                return compiled
        buffer = self._buffer
        last = self._evaluate(x, p, lam)
        g = last[0]
        # An active constraint on fixed variables only (a joint at its bound at both ends of the
        # stroke: its lifted release and checkpoint rows) has an empty row in the KKT matrix; it
        # holds or not whatever the step, and would make the matrix singular. Leave it out (its
        # multiplier adds nothing to ∇L on the free variables).
        empty = ~np.any(buffer[self._jac_at[np.ix_(rows, free_idx)]] != 0.0, axis=1)
        if np.any(empty):
            if np.max(np.abs((target_g - g)[rows[empty]])) > tol:
                return False, lam, 1, "an active constraint on fixed variables is violated", last
            lam[rows[empty]] = 0.0
            rows = rows[~empty]
        target_rows = target_g[rows]
        if steps is not None:
            compiled = self._compiled_newton(steps, x, p, lam, free_idx, rows, target_rows, max_iter, tol, chord,
                                             give_up_diverging, evaluated=True)
            assert compiled is not None  # the rows without entries are out
            return compiled
        index = self._kkt_index(free_idx, rows)
        give_up, previous = math.inf, math.inf
        factors: tuple[np.ndarray, np.ndarray] | None = None  # LU of the KKT matrix, and its pivots
        rhs = np.empty(n_f + rows.size)
        for it in range(1, max_iter + 1):
            # The Hessian only when the KKT matrix is to be factorised afresh.
            if it > 1:
                last = self._evaluate(x, p, lam, hessian=factors is None)
            g, grad_l = last
            # The right-hand side −(∇L, g − target) over the free variables and the active rows
            # (the multipliers of the inactive rows are zero: ∇L is over the active ones).
            np.negative(grad_l[free_idx], out=rhs[:n_f])
            np.subtract(target_rows, g[rows], out=rhs[n_f:])
            residual = float(np.abs(rhs).max(initial=0.0))
            if not math.isfinite(residual):
                return False, lam, it, "diverged", last
            if residual < tol:
                return True, lam, it - 1, "converged", last
            if it == 1 and give_up_diverging:
                give_up = DIVERGENCE * max(residual, 1.0)
            elif residual > give_up:
                return False, lam, it, f"diverged (KKT residual {residual:.0e})", last
            if factors is not None and (not chord or residual > CONTRACTION * previous):
                # The kept factorisation no longer contracts fast: a full Newton step from here.
                last = self._evaluate(x, p, lam)
                factors = None
            previous = residual
            if factors is None:
                # [[∇²L + δI, J_aᵀ], [J_a, 0]] over the free variables and the active rows, gathered
                # from the output in one step. It is symmetric: LAPACK (column-major) takes it as it
                # is, on the transpose, which is the same matrix in the order it wants: no copy.
                kkt = buffer[index]
                # A little primal regularisation, as IPOPT's inertia correction: the objective is
                # flat along some directions of the stroke, which makes the plain KKT matrix singular.
                kkt.ravel()[:n_f * (kkt.shape[0] + 1):kkt.shape[0] + 1] += REGULARISATION
                lu, pivots, info = _dgetrf(kkt.T, overwrite_a=1)
                if info != 0:
                    return False, lam, it, "singular KKT matrix", last
                factors = (lu, pivots)
            # The step (Δx, Δλ) solves K·(Δx, Δλ) = −(∇L, g − target): Newton's with a fresh K,
            # the chord method's with one kept from an earlier iteration (while it contracts the
            # residual at least CONTRACTION-fold per step, cheaper: no Hessian, no factorisation).
            step, info = _dgetrs(*factors, rhs)
            if info != 0:
                return False, lam, it, "singular KKT matrix", last
            if not math.isfinite(float(step.sum())):  # x and lam were finite: so they stay
                return False, lam, it, "diverged", last
            x[free_idx] += step[:n_f]
            lam[rows] += step[n_f:]
        return False, lam, max_iter, "no convergence", self._evaluate(x, p, lam)

    def _compiled_newton(self, steps: tuple[Any, tuple[int, ...]], x: np.ndarray, p: np.ndarray, lam: np.ndarray,
                         free_idx: np.ndarray, rows: np.ndarray, target_rows: np.ndarray, max_iter: int,
                         tol: float, chord: bool, give_up_diverging: bool, *, evaluated: bool
                         ) -> tuple[bool, np.ndarray, int, str, tuple[np.ndarray, np.ndarray]] | None:
        """The loop of :meth:`_newton_steps` in compiled code: the same operations in the same
        order (``newton_steps.c``), on the input buffers; ``x`` and ``lam`` updated from them.
        ``evaluated``: the first evaluation was made (its inputs are still in the input buffers)
        and its rows checked; otherwise the loop makes it, and returns ``None`` if an active row
        is empty on the free variables (for :meth:`_newton_steps` to leave it out)."""
        function, (x_in, p_in, lam_in, buffer, kkt, pivots, rhs, step, iw, w, target, counted, residual, indices,
                   getrf, getrs, hess_at, jac_at) = steps
        n_free, n_rows = free_idx.size, rows.size
        self._work[9][:n_free], self._work[9][n_free:n_free + n_rows] = free_idx, rows
        if not evaluated:
            self._in[0][:], self._in[1][:] = x, p
        self._in[2][:] = lam  # (after an evaluation: the empty rows' multipliers zeroed since)
        self._work[6][:n_rows] = target_rows
        status = function(p_in, x_in, lam_in, indices, n_free, indices + 8 * n_free, n_rows, target,
                          hess_at, jac_at, self.n_x, self._buffer.size - 1, buffer, self._grad_at, max_iter, tol,
                          int(chord), int(give_up_diverging), CONTRACTION, DIVERGENCE, REGULARISATION,
                          int(evaluated), kkt, pivots, rhs, step, iw, w, getrf, getrs, counted, residual)
        if status == 6:
            return None
        x[:], lam[:] = self._in[0], self._in[2]
        iterations, last_residual = int(self._work[7][0]), float(self._work[8][0])
        last = (self._g, self._grad_l)
        if status == 0:
            return True, lam, iterations, "converged", last
        if status == 2:
            return False, lam, iterations, f"diverged (KKT residual {last_residual:.0e})", last
        if status == 4:
            return False, lam, max_iter, "no convergence", last
        return False, lam, iterations, _STATUS[status], last
