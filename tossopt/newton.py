"""Newton's method on the KKT conditions with a known active set: the fast path for warm starts.

A neighbouring request's solution usually has the same active constraints. With those held as
equalities, the optimum is a root of the KKT conditions, which Newton's method reaches in two
or three steps. The result is accepted only if it is a true KKT point of the full problem:
every inactive constraint and bound holds, and every active inequality's multiplier has the
right sign. Otherwise the caller falls back to IPOPT.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .codegen import CompiledFunction

ACTIVE = 1e-9
"""A multiplier larger than this [-] marks its constraint or bound as active."""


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
        # One dense output: a single conversion per call (CasADi's per-output overhead dominates).
        packed = ca.vertcat(g, ca.vec(ca.densify(ca.jacobian(g, x))), ca.gradient(f, x), ca.vec(ca.densify(hess)))
        kkt = ca.Function(name, [x, p, lam], [packed])
        self._kkt = CompiledFunction(kkt, name)
        self.n_x, self.n_g = x.numel(), g.numel()
        self._in = [np.zeros(self.n_x), np.zeros(p.numel()), np.zeros(self.n_g)]
        self._out = np.zeros(kkt.nnz_out(0))

    def wait_compiled(self, timeout: float | None = None) -> bool:
        return self._kkt.wait(timeout)

    def _evaluate(self, x: np.ndarray, p: np.ndarray, lam: np.ndarray) -> tuple[np.ndarray, ...]:
        for buffer, value in zip(self._in, (x, p, lam)):
            buffer[:] = value
        self._kkt.evaluate(self._in, self._out)
        packed = self._out.copy()
        n_x, n_g = self.n_x, self.n_g
        cuts = np.cumsum([n_g, n_g * n_x, n_x])
        g, jac, grad, hess = np.split(packed, cuts)
        # CasADi stores matrices column-major.
        return g, jac.reshape(n_x, n_g).T, grad, hess.reshape(n_x, n_x).T

    def solve(self, x0: np.ndarray, lam_g0: np.ndarray, lam_x0: np.ndarray, p: np.ndarray,
              lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray,
              *, max_iter: int = 8, tol: float = 1e-10) -> NewtonResult:
        """Refine a warm start; ``success`` only for a verified KKT point of the full problem."""
        x = np.clip(np.asarray(x0, float), lbx, ubx)
        # Active constraints and which bound each sits at.
        eq_g = lbg == ubg
        act_g = eq_g | (np.abs(lam_g0) > ACTIVE)
        target_g = np.where(eq_g, lbg, np.where(lam_g0 > 0, ubg, lbg))
        fixed = (lbx == ubx) | (np.abs(lam_x0) > ACTIVE)
        bound_x = np.where(lbx == ubx, lbx, np.where(lam_x0 > 0, ubx, lbx))
        if np.any(~np.isfinite(target_g[act_g])) or np.any(~np.isfinite(bound_x[fixed])):
            return NewtonResult(x, lam_g0, lam_x0, False, 0, "active set at an infinite bound")
        x[fixed] = bound_x[fixed]
        free = ~fixed
        rows = np.flatnonzero(act_g)
        lam = np.where(act_g, lam_g0, 0.0)
        n_f, n_a = int(free.sum()), rows.size
        for it in range(1, max_iter + 1):
            g, jac, grad, hess = self._evaluate(x, p, lam)
            j_a = jac[np.ix_(rows, np.flatnonzero(free))]
            kkt = np.zeros((n_f + n_a, n_f + n_a))
            kkt[:n_f, :n_f] = hess[np.ix_(free, free)]
            kkt[:n_f, n_f:] = j_a.T
            kkt[n_f:, :n_f] = j_a
            rhs = np.concatenate([-grad[free], target_g[rows] - g[rows]])
            try:
                sol = np.linalg.solve(kkt, rhs)
            except np.linalg.LinAlgError:
                return NewtonResult(x, lam, lam_x0, False, it, "singular KKT matrix")
            step = sol[:n_f]
            x[free] += step
            lam = np.zeros(self.n_g)
            lam[rows] = sol[n_f:]
            if np.max(np.abs(step), initial=0.0) < tol:
                break
        else:
            return NewtonResult(x, lam, lam_x0, False, max_iter, "no convergence")
        g, jac, grad, _ = self._evaluate(x, p, lam)
        lam_x = np.zeros(self.n_x)
        lam_x[fixed] = -(grad + jac.T @ lam)[fixed]
        stationarity = np.max(np.abs((grad + jac.T @ lam + lam_x)[free]), initial=0.0)
        feasible = np.all(g >= lbg - 1e-9) and np.all(g <= ubg + 1e-9)
        in_bounds = np.all(x >= lbx - 1e-12) and np.all(x <= ubx + 1e-12)
        ineq = act_g & ~eq_g
        signs_ok = np.all(np.where(target_g[ineq] == ubg[ineq], lam[ineq] >= -ACTIVE, lam[ineq] <= ACTIVE))
        bounds_ineq = fixed & (lbx != ubx)
        signs_ok = signs_ok and np.all(
            np.where(bound_x[bounds_ineq] == ubx[bounds_ineq], lam_x[bounds_ineq] >= -ACTIVE,
                     lam_x[bounds_ineq] <= ACTIVE))
        if not (feasible and in_bounds):
            return NewtonResult(x, lam, lam_x, False, it, "the active set changed (a constraint is violated)")
        if not signs_ok:
            return NewtonResult(x, lam, lam_x, False, it, "the active set changed (a multiplier has the wrong sign)")
        if stationarity > 1e-7:
            return NewtonResult(x, lam, lam_x, False, it, f"not stationary ({stationarity:.1e})")
        return NewtonResult(x, lam, lam_x, True, it, "converged")
