/* Newton's method on the KKT system of one active set: the loop of tossopt.newton's
 * KKTNewton._newton_steps, step for step, in C.
 *
 * Compiled into the same library as the CasADi-generated KKT functions it evaluates; the
 * prologue written by tossopt.newton defines TOSSOPT_KKT and TOSSOPT_FIRST_ORDER (their names)
 * before this file. LAPACK's dgetrf and dgetrs come in as function pointers (SciPy's own, so
 * the factorisation is the one the Python loop makes). Every operation is the Python loop's, in
 * its order, so both give the same iterates; see that loop for what each step is for.
 */
#include <math.h>
#include <string.h>

typedef void (*tossopt_getrf)(int *, int *, double *, int *, int *, int *);
typedef void (*tossopt_getrs)(char *, int *, int *, double *, int *, int *, double *, int *, int *);

enum { TOSSOPT_CONVERGED = 0, TOSSOPT_NOT_FINITE = 1, TOSSOPT_GAVE_UP = 2, TOSSOPT_SINGULAR = 3,
       TOSSOPT_NO_CONVERGENCE = 4, TOSSOPT_EVALUATION_FAILED = 5, TOSSOPT_EMPTY_ROWS = 6 };

/* One evaluation at (x, p, lam) into out: the full KKT output, or its first-order prefix. */
static int tossopt_evaluate(int full, const double *x, const double *p, const double *lam, double *out,
                            casadi_int *iw, double *w) {
  const casadi_real *arg[16] = {x, p, lam};
  casadi_real *res[16] = {out};
  return full ? TOSSOPT_KKT(arg, res, iw, w, 0) : TOSSOPT_FIRST_ORDER(arg, res, iw, w, 0);
}

/* With `evaluated`, the buffer holds the full evaluation at (x, p, lam) on entry and the caller
 * has checked the active rows against it; otherwise the loop evaluates first and returns
 * TOSSOPT_EMPTY_ROWS, changing nothing else, if an active row has no entry on the free variables
 * (the caller leaves such rows out). Updates x and lam in place; returns one of the codes above,
 * with the iterations and the last residual. At return the buffer holds the last evaluation. */
int tossopt_newton_steps(const double *p, double *x, double *lam, const long long *free_idx, long long n_free,
                         const long long *rows, long long n_rows, const double *target_rows,
                         const long long *hess_at, const long long *jac_at, long long n_x, long long zero,
                         double *buffer, long long grad_at, long long max_iter,
                         double tol, int chord, int give_up_diverging, double contraction, double divergence,
                         double regularisation, int evaluated, double *kkt, int *pivots, double *rhs, double *step,
                         casadi_int *iw, double *w, void *getrf, void *getrs, long long *iterations,
                         double *residual_out) {
  int n = (int)(n_free + n_rows), one = 1, info = 0, factorised = 0;
  char no_transpose = 'N';
  double give_up = INFINITY, previous = INFINITY, residual = 0.0;
  for (long long it = 1; it <= max_iter; ++it) {
    *iterations = it;
    /* The Hessian only when the KKT matrix is to be factorised afresh. */
    if ((it > 1 || !evaluated) && tossopt_evaluate(!factorised, x, p, lam, buffer, iw, w))
      return TOSSOPT_EVALUATION_FAILED;
    if (it == 1 && !evaluated) {
      for (long long r = 0; r < n_rows; ++r) {
        const long long *jr = jac_at + rows[r] * n_x;
        int nonzero = 0;
        for (long long k = 0; k < n_free && !nonzero; ++k) nonzero = buffer[jr[free_idx[k]]] != 0.0;
        if (!nonzero) return TOSSOPT_EMPTY_ROWS;
      }
    }
    residual = 0.0;
    int finite = 1;
    for (long long i = 0; i < n_free; ++i) rhs[i] = -buffer[grad_at + free_idx[i]];
    for (long long r = 0; r < n_rows; ++r) rhs[n_free + r] = target_rows[r] - buffer[rows[r]];
    for (int i = 0; i < n; ++i) {
      double a = fabs(rhs[i]);
      if (!isfinite(a)) finite = 0;
      else if (a > residual) residual = a;
    }
    *residual_out = residual;
    if (!finite) return TOSSOPT_NOT_FINITE;
    if (residual < tol) {
      *iterations = it - 1;
      return TOSSOPT_CONVERGED;
    }
    if (it == 1 && give_up_diverging) give_up = divergence * (residual > 1.0 ? residual : 1.0);
    else if (residual > give_up) return TOSSOPT_GAVE_UP;
    if (factorised && (!chord || residual > contraction * previous)) {
      if (tossopt_evaluate(1, x, p, lam, buffer, iw, w)) return TOSSOPT_EVALUATION_FAILED;
      factorised = 0;
    }
    previous = residual;
    if (!factorised) {
      /* The symmetric KKT matrix [[H, J_a^T], [J_a, 0]] gathered from the output by the positions
       * of the Hessian's and the Jacobian's entries in it (those of structural zeros point at a
       * zero), in the Python loop's (row-major) layout, which is also LAPACK's (column-major)
       * for a symmetric matrix. */
      for (long long i = 0; i < n_free; ++i) {
        const long long *h = hess_at + free_idx[i] * n_x;
        for (long long k = 0; k < n_free; ++k) kkt[i * n + k] = buffer[h[free_idx[k]]];
        for (long long r = 0; r < n_rows; ++r) kkt[i * n + n_free + r] = buffer[jac_at[rows[r] * n_x + free_idx[i]]];
      }
      for (long long r = 0; r < n_rows; ++r) {
        const long long *jr = jac_at + rows[r] * n_x;
        for (long long k = 0; k < n_free; ++k) kkt[(n_free + r) * n + k] = buffer[jr[free_idx[k]]];
        for (long long c = 0; c < n_rows; ++c) kkt[(n_free + r) * n + n_free + c] = buffer[zero];
      }
      for (long long i = 0; i < n_free; ++i) kkt[i * (n + 1)] += regularisation;
      ((tossopt_getrf)getrf)(&n, &n, kkt, &n, pivots, &info);
      if (info != 0) return TOSSOPT_SINGULAR;
      factorised = 1;
    }
    memcpy(step, rhs, (size_t)n * sizeof(double));
    ((tossopt_getrs)getrs)(&no_transpose, &n, &one, kkt, &n, pivots, step, &n, &info);
    if (info != 0) return TOSSOPT_SINGULAR;
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += step[i];
    if (!isfinite(sum)) return TOSSOPT_NOT_FINITE;
    for (long long i = 0; i < n_free; ++i) x[free_idx[i]] += step[i];
    for (long long r = 0; r < n_rows; ++r) lam[rows[r]] += step[n_free + r];
  }
  *iterations = max_iter;
  if (tossopt_evaluate(1, x, p, lam, buffer, iw, w)) return TOSSOPT_EVALUATION_FAILED;
  return TOSSOPT_NO_CONVERGENCE;
}
