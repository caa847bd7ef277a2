/* The 1 ms samples of a throw's stroke in one pass, in C: the sample times of
 * ThrowTrajectory.times, the path (s, ds, dds, ddds) of ThrowTrajectory.sample_path from the
 * trajectory's jerk phases, each sample's torques and ball height from the compiled per-sample
 * line dynamics (tossopt.dynamics; the prologue written there defines TOSSOPT_LINE, its name),
 * and what the plan checks keep of them: the path's extremes, each joint's largest torque over
 * its effort limit with where it is, and the lowest ball height. The same numbers as the NumPy
 * checks in tossopt.verify (the same operations on the same samples).
 */
#include <math.h>

/* summary: samples, s min, s max, max |ds|, max |dds|, max |ddds|, lowest height.
 * peaks (nq rows of 6 + nq): the joint's largest |torque| / effort, its sample, the path
 * (s, ds, dds, ddds) there and the torques there. */
int tossopt_line_samples(const double *phases, long long n_phases, double duration, double release_time, double dt,
                         const double *q_pre, const double *u, const double *effort, long long nq,
                         casadi_int *iw, double *w, double *row, double *summary, double *peaks) {
  const double *start = phases, *jerk = phases + n_phases, *acc = phases + 2 * n_phases;
  const double *vel = phases + 3 * n_phases, *pos = phases + 4 * n_phases;
  long long n_grid = (long long)ceil(duration / dt);
  long long grid_at_release = 0; /* searchsorted(grid, release_time), side left */
  while (grid_at_release < n_grid && (double)grid_at_release * dt < release_time) ++grid_at_release;
  int insert = !((grid_at_release < n_grid && (double)grid_at_release * dt == release_time) ||
                 release_time >= duration);
  long long n = n_grid + 1 + insert, phase = 0;
  double s_min = INFINITY, s_max = -INFINITY, v_max = 0.0, a_max = 0.0, j_max = 0.0, lowest = INFINITY;
  for (long long j = 0; j < nq; ++j) peaks[j * (6 + nq)] = -1.0;
  for (long long i = 0; i < n; ++i) {
    double t;
    if (insert && i == grid_at_release) t = release_time;
    else if (i == n - 1) t = duration;
    else t = (double)(insert && i > grid_at_release ? i - 1 : i) * dt;
    if (t < 0.0) t = 0.0;
    if (t > duration) t = duration;
    /* the last phase starting at or before t (the samples come in time order) */
    while (phase + 1 < n_phases && start[phase + 1] <= t) ++phase;
    double h = t - start[phase], j = jerk[phase], a = acc[phase], v = vel[phase], p = pos[phase];
    double path[4] = {p + h * (v + h * (a / 2 + h * j / 6)), v + h * (a + h * j / 2), a + h * j, j};
    if (path[0] < s_min) s_min = path[0];
    if (path[0] > s_max) s_max = path[0];
    if (fabs(path[1]) > v_max) v_max = fabs(path[1]);
    if (fabs(path[2]) > a_max) a_max = fabs(path[2]);
    if (fabs(path[3]) > j_max) j_max = fabs(path[3]);
    const casadi_real *arg[16] = {path, q_pre, u};
    casadi_real *res[16] = {row};
    if (TOSSOPT_LINE(arg, res, iw, w, 0)) return 1;
    if (row[nq] < lowest) lowest = row[nq];
    for (long long k = 0; k < nq; ++k) {
      double *peak = peaks + k * (6 + nq), ratio = fabs(row[k]) / effort[k];
      if (ratio > peak[0]) {
        peak[0] = ratio;
        peak[1] = (double)i;
        for (int c = 0; c < 4; ++c) peak[2 + c] = path[c];
        for (long long m = 0; m < nq; ++m) peak[6 + m] = row[m];
      }
    }
  }
  summary[0] = (double)n;
  summary[1] = s_min;
  summary[2] = s_max;
  summary[3] = v_max;
  summary[4] = a_max;
  summary[5] = j_max;
  summary[6] = lowest;
  return 0;
}
