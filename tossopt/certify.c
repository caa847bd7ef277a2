/* The continuous certificate of tossopt.collision (its _certify), step for step, in C, over a
 * compiled closed-form bound function (one of tossopt.collision's, found in its own library and
 * passed in as a function pointer with its work arrays).
 *
 * A line is either the stroke, x = s with the bound function's inputs (s, q_pre, u) and a constant
 * rate, or the ball's flight, x = t since release with the inputs ((s(t), t), q_pre, u, p0, v0),
 * s(t) and its rate from the stop segment's jerk phases and the rate ball_speed + |ds/dt|·robot_speed.
 * The distance at x is the smallest of the function's first `columns` outputs.
 */
#include <math.h>

typedef long long int tossopt_int;
typedef int (*tossopt_bound)(const double **arg, double **res, tossopt_int *iw, double *w, int mem);

typedef struct {
  tossopt_bound function;
  long long columns;
  const double *inputs[5]; /* the bound function's inputs after the sample */
  const double *phases;    /* NULL on the stroke; else 8 phase starts, then j, a, v, p of the 7 phases */
  double duration, rate, ball_speed, robot_speed;
  double *values;
  tossopt_int *iw;
  double *w;
  long long samples;
} tossopt_line;

/* The stop segment at time t (held at its end state after its duration): s and ds/dt. */
static void tossopt_path(const double *phases, double duration, double t, double *s, double *ds) {
  const double *start = phases, *j = phases + 8, *a = phases + 15, *v = phases + 22, *p = phases + 29;
  if (t < 0.0) t = 0.0;
  if (t > duration) t = duration;
  int k = 0;
  while (k < 6 && start[k + 1] <= t) ++k;
  double h = t - start[k];
  *s = p[k] + h * (v[k] + h * (a[k] / 2 + h * j[k] / 6));
  *ds = v[k] + h * (a[k] + h * j[k] / 2);
}

static double tossopt_distance(tossopt_line *line, double x, long long *pair, double *rate) {
  double sample[2] = {x, x};
  const double *arg[16] = {sample, line->inputs[0], line->inputs[1], line->inputs[2], line->inputs[3]};
  double *res[16] = {line->values};
  *rate = line->rate;
  if (line->phases != 0) {
    double ds;
    tossopt_path(line->phases, line->duration, x, &sample[0], &ds);
    *rate = line->ball_speed + fabs(ds) * line->robot_speed;
  }
  line->samples += 1;
  line->function(arg, res, line->iw, line->w, 0);
  long long best = 0;
  for (long long c = 1; c < line->columns; ++c)
    if (line->values[c] < line->values[best]) best = c;
  *pair = best;
  return line->values[best];
}

/* result: the smallest sampled distance, its column, where, whether [x0, x1] was certified, where
 * the check ended, and the samples taken. */
int tossopt_certify(void *function, long long columns, const double *q_pre, const double *u, const double *p0,
                    const double *v0, const double *phases, double duration, double rate, double ball_speed,
                    double robot_speed, double x0, double x1, double margin, double stop_at, double resolution,
                    double *values, tossopt_int *iw, double *w, double *result) {
  tossopt_line line = {(tossopt_bound)function, columns, {q_pre, u, p0, v0, 0}, phases, duration, rate,
                       ball_speed, robot_speed, values, iw, w, 0};
  long long k, kn;
  double rate_x, rate_n;
  double d = tossopt_distance(&line, x0, &k, &rate_x);
  double best_d = d, best_x = x0, ok = 1.0, last = x1;
  long long best_k = k;
  if (d <= margin) {
    ok = 0.0;
    last = x0;
  } else {
    double x = x0, slope = 0.0, dn = d, xn = x0;
    while (x < x1 && d < stop_at) {
      if (rate_x <= 0.0) break; /* certified to x1 */
      double shortest = 2.0 * resolution / rate_x;
      double denominator = rate_x - (slope < 0.0 ? slope : 0.0);
      double step = 2.0 * (d - margin) / (denominator > 1e-12 ? denominator : 1e-12);
      int failed = 0;
      for (;;) {
        if (step < shortest) {
          failed = 1;
          break;
        }
        xn = x + step < x1 ? x + step : x1;
        dn = tossopt_distance(&line, xn, &kn, &rate_n);
        if (dn < best_d) {
          best_d = dn;
          best_k = kn;
          best_x = xn;
        }
        if (dn > margin && (d - margin) + (dn - margin) >= rate_x * (xn - x)) break;
        double shorter = (d - margin + (dn - margin > 0.0 ? dn - margin : 0.0)) / rate_x;
        step = step / 2 < shorter ? step / 2 : shorter;
      }
      if (failed) {
        ok = 0.0;
        last = x;
        break;
      }
      slope = (dn - d) / (xn - x);
      x = xn;
      d = dn;
      rate_x = rate_n;
    }
    if (ok != 0.0 && d >= stop_at) last = x;
  }
  result[0] = best_d;
  result[1] = (double)best_k;
  result[2] = best_x;
  result[3] = ok;
  result[4] = last;
  result[5] = (double)line.samples;
  return 0;
}

/* The smallest output of a compiled function of one sample (s(t), t) over the times
 * t = t0 + k·((t0 + dt) − t0), k < n (as NumPy's arange(t0, ·, dt) makes them) on the stop
 * segment, with the function's inputs after the sample: tossopt.verify's exit-gap check. */
int tossopt_segment_min(void *function, const double *phases, double duration, double t0, double dt, long long n,
                        const double *in1, const double *in2, const double *in3, const double *in4,
                        double *values, tossopt_int *iw, double *w, double *result) {
  double delta = (t0 + dt) - t0, smallest = INFINITY, ds;
  for (long long k = 0; k < n; ++k) {
    double sample[2];
    sample[1] = t0 + (double)k * delta;
    tossopt_path(phases, duration, sample[1], &sample[0], &ds);
    const double *arg[16] = {sample, in1, in2, in3, in4};
    double *res[16] = {values};
    if (((tossopt_bound)function)(arg, res, iw, w, 0)) return 1;
    if (values[0] < smallest) smallest = values[0];
  }
  result[0] = smallest;
  return 0;
}
