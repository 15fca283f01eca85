"""C sources written beside the generated model: the driver and the benchmark.

The templates are ``string.Template`` texts; the numbers go in with ``repr``
(17 significant digits), so the C program holds exactly the Python values.
The driver's torque program follows :func:`tmeasy_sym.codegen.fixed_step.torque_program`
operation for operation.
"""

from __future__ import annotations

import math
from dataclasses import fields
from string import Template

from ..model.combined import model_parameter_names
from ..model.quarter_car import car_parameter_names
from ..params.parameters import QuarterCarParameters, TireParameters
from ..sim.scenario import Scenario
from .fixed_step import SCHEMES, StepOptions, phase_table, step_count

#: State and inputs at which ``bench.c`` times the functions (rolling uphill).
BENCH_STATE = (5.0, 4.0, 14.0, 0.003)
BENCH_TORQUES = (500.0, 0.0)

_PARAMETERS = Template("""\
#define N_TIRE $n_tire
#define N_CAR $n_car

/* Tire "$tire_name" ($tire_source), the input p_tire / p */
static double p_tire[N_TIRE] = {
$tire_values
};
/* Quarter car, the input p_car */
static double p_car[N_CAR] = {
$car_values
};
static const double ALPHA = $alpha; /* slope [rad] = $alpha_deg deg */
""")

_DRIVER = Template("""\
/* main.c: the "$scenario" maneuver at a fixed step of $step_ms ms with the
 * generated tmeasy_step ($scheme), its fixed part done once
 * (tmeasy_step_prepare, then tmeasy_step_prepared at each step).
 * Written by tmeasy-sym (tmeasy codegen).
 *
 * Build:  cc -O2 -fno-math-errno -o tmeasy_hill main.c tmeasy.c -lm
 * Run:    ./tmeasy_hill [-o trajectory.csv] [-e EVERY] [-r REPEATS] [-s NAME=VALUE]...
 *   -o  write t [s], x [m], v [m/s], Omega [rad/s], xe [m], Fx [N], TB [N m]
 *       every EVERY-th step (default 1) as CSV
 *   -r  integrate REPEATS times (default 1); wall_s is the fastest
 *   -s  replace a default tire or car value by name (not validated here;
 *       `tmeasy codegen --set NAME=VALUE` validates and writes it in)
 * Prints "key value" lines: steps, step_s, simulated_s, wall_s (the
 * integration loop only), us_per_step, real_time_factor, cpu_s and
 * cpu_real_time_factor (the process's CPU time of the same loop: on a
 * shared machine, the time it ran), the final state.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "tmeasy.h"

$parameters
static const char *const TIRE_NAMES[N_TIRE] = {$tire_names};
static const char *const CAR_NAMES[N_CAR] = {$car_names};
#define N_STEPS ${steps}L
#define N_PHASES $n_phases
static const double STEP = $step; /* [s] */
static const double X0[4] = {$x0}; /* x [m], v [m/s], Omega [rad/s], xe [m] */
/* start [s], end [s], duration [s], TD start, TD end, TBmax start, TBmax end [N m] */
static const double PHASES[N_PHASES][7] = {
$phases
};

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* TD, TBmax [N m] held over step k: the program at t = (k + 1/2)*STEP */
static void torques(long k, int *phase, double *TD, double *TBmax) {
  double t = ((double)k + 0.5) * STEP, u;
  const double *p;
  while (*phase < N_PHASES - 1 && t >= PHASES[*phase][1]) ++*phase;
  p = PHASES[*phase];
  u = (t - p[0]) / p[2];
  *TD = p[3] + (p[4] - p[3]) * u;
  *TBmax = p[5] + (p[6] - p[5]) * u;
}

/* Work arrays that serve tmeasy_step_prepare and tmeasy_step_prepared */
#define SZ_ARG (tmeasy_step_prepare_SZ_ARG + tmeasy_step_prepared_SZ_ARG)
#define SZ_RES (tmeasy_step_prepare_SZ_RES + tmeasy_step_prepared_SZ_RES)
#define SZ_IW (tmeasy_step_prepare_SZ_IW + tmeasy_step_prepared_SZ_IW + 1)
#define SZ_W (tmeasy_step_prepare_SZ_W + tmeasy_step_prepared_SZ_W + 1)
#define N_Q_MAX 1024

/* traj: 4*(N_STEPS + 1) states; inputs: 2*N_STEPS torques. 0 on success.
 * The fixed part of the step (slope, tire and car values, h) is computed
 * once by tmeasy_step_prepare; tmeasy_step_prepared takes each step. */
static int integrate(double *traj, double *inputs) {
  const casadi_real *arg[SZ_ARG];
  casadi_real *res[SZ_RES], q[N_Q_MAX];
  casadi_int iw[SZ_IW];
  casadi_real w[SZ_W];
  double h = STEP, alpha = ALPHA;
  int phase = 0, flag = 0, mem;
  long k;
  if (tmeasy_step_prepare_sparsity_out(0)[0] > N_Q_MAX) return 1;
  memcpy(traj, X0, sizeof X0);
  arg[0] = &alpha;
  arg[1] = p_tire;
  arg[2] = p_car;
  arg[3] = &h;
  res[0] = q;
  if (tmeasy_step_prepare(arg, res, iw, w, 0)) return 1;
  arg[3] = q;
  mem = tmeasy_step_prepared_checkout();
  for (k = 0; k < N_STEPS && !flag; ++k) {
    torques(k, &phase, inputs + 2 * k, inputs + 2 * k + 1);
    arg[0] = traj + 4 * k;
    arg[1] = inputs + 2 * k;
    arg[2] = inputs + 2 * k + 1;
    res[0] = traj + 4 * (k + 1);
    flag = tmeasy_step_prepared(arg, res, iw, w, mem);
  }
  tmeasy_step_prepared_release(mem);
  return flag;
}

static int write_csv(const char *path, const double *traj, const double *inputs, long every) {
  const casadi_real *arg[tmeasy_quarter_car_SZ_ARG];
  casadi_real *res[tmeasy_quarter_car_SZ_RES], ode[4], Fx, TB, sxN, Fz, rOmega;
  casadi_int iw[tmeasy_quarter_car_SZ_IW + 1];
  casadi_real w[tmeasy_quarter_car_SZ_W + 1];
  double alpha = ALPHA;
  long k, j, col;
  FILE *out = fopen(path, "w");
  if (!out) return 1;
  res[0] = ode; res[1] = &Fx; res[2] = &TB; res[3] = &sxN; res[4] = &Fz; res[5] = &rOmega;
  arg[3] = &alpha;
  arg[4] = p_tire;
  arg[5] = p_car;
  fprintf(out, "t [s],x [m],v [m/s],Omega [rad/s],xe [m],Fx [N],TB [N m]\\n");
  for (k = 0; k <= N_STEPS; k += every) {
    j = k > 0 ? k - 1 : 0; /* the inputs of the step that ended at t */
    arg[0] = traj + 4 * k;
    arg[1] = inputs + 2 * j;
    arg[2] = inputs + 2 * j + 1;
    if (tmeasy_quarter_car(arg, res, iw, w, 0)) break;
    fprintf(out, "%.17g", (double)k * STEP);
    for (col = 0; col < 4; ++col) fprintf(out, ",%.17g", traj[4 * k + col]);
    fprintf(out, ",%.17g,%.17g\\n", Fx, TB);
  }
  return fclose(out) || k <= N_STEPS;
}

static int set_value(const char *item) {
  const char *eq = strchr(item, '=');
  size_t n = eq ? (size_t)(eq - item) : 0;
  int i;
  for (i = 0; eq && i < N_TIRE; ++i)
    if (strlen(TIRE_NAMES[i]) == n && !strncmp(item, TIRE_NAMES[i], n))
      return p_tire[i] = atof(eq + 1), 0;
  for (i = 0; eq && i < N_CAR; ++i)
    if (strlen(CAR_NAMES[i]) == n && !strncmp(item, CAR_NAMES[i], n))
      return p_car[i] = atof(eq + 1), 0;
  fprintf(stderr, "-s %s: not NAME=VALUE with a tire or car name\\n", item);
  return 1;
}

int main(int argc, char **argv) {
  const char *csv = NULL;
  long every = 1;
  int repeats = 1, i;
  double best = 1e300, best_cpu = 1e300, wall, cpu, *traj, *inputs, *x;
  for (i = 1; i < argc; ++i) {
    if (i + 1 < argc && !strcmp(argv[i], "-o")) csv = argv[++i];
    else if (i + 1 < argc && !strcmp(argv[i], "-e")) every = atol(argv[++i]);
    else if (i + 1 < argc && !strcmp(argv[i], "-r")) repeats = atoi(argv[++i]);
    else if (i + 1 < argc && !strcmp(argv[i], "-s")) { if (set_value(argv[++i])) return 2; }
    else {
      fprintf(stderr, "usage: %s [-o FILE.csv] [-e EVERY] [-r REPEATS] [-s NAME=VALUE]\\n",
              argv[0]);
      return 2;
    }
  }
  if (every < 1 || repeats < 1) { fprintf(stderr, "-e and -r must be >= 1\\n"); return 2; }
  traj = malloc(4 * (N_STEPS + 1) * sizeof *traj);
  inputs = malloc(2 * N_STEPS * sizeof *inputs);
  if (!traj || !inputs) { fprintf(stderr, "out of memory\\n"); return 1; }
  for (i = 0; i < repeats; ++i) {
    wall = now();
    cpu = cpu_now();
    if (integrate(traj, inputs)) { fprintf(stderr, "tmeasy_step failed\\n"); return 1; }
    cpu = cpu_now() - cpu;
    wall = now() - wall;
    if (wall < best) best = wall;
    if (cpu < best_cpu) best_cpu = cpu;
  }
  x = traj + 4 * N_STEPS;
  printf("steps %ld\\nstep_s %.17g\\nsimulated_s %.17g\\n", N_STEPS, STEP, N_STEPS * STEP);
  printf("wall_s %.9g\\nus_per_step %.6g\\n", best, 1e6 * best / N_STEPS);
  printf("real_time_factor %.6g\\n", N_STEPS * STEP / best);
  printf("cpu_s %.9g\\ncpu_real_time_factor %.6g\\n", best_cpu, N_STEPS * STEP / best_cpu);
  printf("x_m %.17g\\nv_m_s %.17g\\nOmega_rad_s %.17g\\nxe_m %.17g\\n", x[0], x[1], x[2], x[3]);
  if (csv && write_csv(csv, traj, inputs, every)) {
    fprintf(stderr, "cannot write %s\\n", csv);
    return 1;
  }
  free(traj);
  free(inputs);
  return 0;
}
""")

#: The timing loop of the C benchmarks (``bench.c`` here, ``bench_vehicle.c`` of
#: :mod:`~tmeasy_sym.codegen.vehicle`): ``now()`` and ``per_call()``, on the work
#: arrays ``iw`` and ``w`` the including source declares.
TIMING_C = """\
typedef int (*casadi_fun)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
static double sink = 0.0;

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Seconds per call of f; *vary is perturbed so that no call repeats the last. */
static double per_call(casadi_fun f, const casadi_real **arg, casadi_real **res,
                       double *vary, const double *watch, long n) {
  double base = *vary, best = 1e300, t;
  long i;
  int run;
  for (run = 0; run < 3; ++run) {
    t = now();
    for (i = 0; i < n; ++i) {
      *vary = base * (1.0 + 1e-9 * (double)(i & 1023));
      f(arg, res, iw, w, 0);
      sink += *watch;
    }
    t = (now() - t) / (double)n;
    if (t < best) best = t;
  }
  *vary = base;
  return best;
}
"""

_BENCH = Template("""\
/* bench.c: nanoseconds per call of the generated functions, each looped
 * N times (default 1000000; best of 3 runs).  Written by tmeasy-sym.
 * NAME_ns: independent calls (the processor may overlap one call with the
 * next); NAME_chained_ns: steps taken one after another, each from the
 * last one's result, as a simulation takes them.
 * Build:  cc -O2 -fno-math-errno -o tmeasy_bench bench.c tmeasy.c -lm
 * Run:    ./tmeasy_bench [N]     prints "NAME_ns VALUE" lines
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "tmeasy.h"

$parameters
static casadi_int iw[256];
static casadi_real w[256];
$timing
/* Seconds per step of f, each step from the last one's result, in runs of
 * 1000 steps that restart at x0; arg[0] is pointed at the running state. */
static double per_step(casadi_fun f, const casadi_real **arg, const double *x0, long n) {
  double x[4], best = 1e300, t;
  casadi_real *res[1] = {x};
  const casadi_real *saved = arg[0];
  long i, j, runs = n / 1000 > 0 ? n / 1000 : 1;
  int run;
  arg[0] = x;
  for (run = 0; run < 3; ++run) {
    t = now();
    for (i = 0; i < runs; ++i) {
      x[0] = x0[0], x[1] = x0[1], x[2] = x0[2], x[3] = x0[3];
      for (j = 0; j < 1000; ++j) f(arg, res, iw, w, 0);
      sink += x[1];
    }
    t = (now() - t) / (1000.0 * (double)runs);
    if (t < best) best = t;
  }
  arg[0] = saved;
  return best;
}

int main(int argc, char **argv) {
  long n = argc > 1 ? atol(argv[1]) : 1000000L;
  double state[4] = {$state}, TD = $TD, TBmax = $TBmax, alpha = ALPHA, h = $step;
  double vx = state[1], vy = 0.0, Omega = state[2], Fz = $Fz, xe = state[3], ye = 0.0, rD = $rD;
  double out[64];
  const casadi_real *tire_arg[8] = {&vx, &vy, &Omega, &Fz, &xe, &ye, &rD, p_tire};
  const casadi_real *car_arg[7] = {state, &TD, &TBmax, &alpha, p_tire, p_car, &h};
  casadi_real *res[7] = {out, out + 8, out + 16, out + 24, out + 32, out + 40, out + 48};
  double q_step[1024], q_rhs[1024];
  const casadi_real *fixed_arg[4] = {&alpha, p_tire, p_car, &h};
  const casadi_real *step_arg[4] = {state, &TD, &TBmax, q_step};
  const casadi_real *rhs_arg[4] = {state, &TD, &TBmax, q_rhs};
  casadi_real *q_res[2] = {q_step, q_rhs};
  if (tmeasy_tire_SZ_W > 256 || tmeasy_rhs_jac_SZ_W > 256 || tmeasy_step_SZ_W > 256 ||
      tmeasy_tire_SZ_IW > 256 || tmeasy_rhs_jac_SZ_IW > 256 || tmeasy_step_SZ_IW > 256 ||
      tmeasy_step_prepared_SZ_W > 256 || tmeasy_rhs_jac_prepared_SZ_W > 256 ||
      tmeasy_step_prepare_SZ_W > 256 || tmeasy_rhs_jac_prepare_SZ_W > 256 ||
      tmeasy_step_prepare_sparsity_out(0)[0] > 1024 ||
      tmeasy_rhs_jac_prepare_sparsity_out(0)[0] > 1024) {
    fprintf(stderr, "work arrays too small\\n");
    return 1;
  }
  if (tmeasy_step_prepare(fixed_arg, q_res, iw, w, 0) ||
      tmeasy_rhs_jac_prepare(fixed_arg, q_res + 1, iw, w, 0)) {
    fprintf(stderr, "prepare failed\\n");
    return 1;
  }
  printf("tmeasy_tire_ns %.6g\\n", 1e9 * per_call(tmeasy_tire, tire_arg, res, &vx, out, n));
  printf("tmeasy_rhs_jac_ns %.6g\\n",
         1e9 * per_call(tmeasy_rhs_jac, car_arg, res, state + 1, out + 8, n));
  printf("tmeasy_step_ns %.6g\\n", 1e9 * per_call(tmeasy_step, car_arg, res, state + 1, out, n));
  printf("tmeasy_rhs_jac_prepared_ns %.6g\\n",
         1e9 * per_call(tmeasy_rhs_jac_prepared, rhs_arg, res, state + 1, out + 8, n));
  printf("tmeasy_step_prepared_ns %.6g\\n",
         1e9 * per_call(tmeasy_step_prepared, step_arg, res, state + 1, out, n));
  printf("tmeasy_step_chained_ns %.6g\\n", 1e9 * per_step(tmeasy_step, car_arg, state, n));
  printf("tmeasy_step_prepared_chained_ns %.6g\\n",
         1e9 * per_step(tmeasy_step_prepared, step_arg, state, n));
  return sink == 12345.678; /* keeps the results alive */
}
""")


def _c_number(value: float) -> str:
    """A C literal of ``value`` that reads back as the same double."""
    return repr(float(value))


def _values_block(values, names, units) -> str:
    return "\n".join(
        f"    {_c_number(v)}, /* {n} [{units.get(n) or '-'}] */"
        for v, n in zip(values, names, strict=True)
    )


def _units(cls) -> dict[str, str]:
    return {f.name: f.metadata.get("unit") for f in fields(cls)}


def parameters_source(tire: TireParameters, car: QuarterCarParameters, scenario: Scenario) -> str:
    """The C arrays of the default parameter values and the slope."""
    tire_names, car_names = model_parameter_names(tire), car_parameter_names()
    return _PARAMETERS.substitute(
        n_tire=len(tire_names),
        n_car=len(car_names),
        tire_name=tire.name.replace("*/", "* /"),
        tire_source=tire.source.replace("*/", "* /"),
        tire_values=_values_block(
            [getattr(tire, n) for n in tire_names], tire_names, _units(TireParameters)
        ),
        car_values=_values_block(
            [getattr(car, n) for n in car_names], car_names, _units(QuarterCarParameters)
        ),
        alpha=_c_number(scenario.alpha),
        alpha_deg=f"{scenario.alpha_deg:g}",
    )


def scheme_description(options: StepOptions) -> str:
    """The scheme in words, for the comments of the C sources."""
    if not options.iterates:
        return SCHEMES[options.scheme]
    rule = options.scheme.replace("_", " ")
    return f"{rule} rule, {options.newton_iterations} Newton iterations"


def driver_source(
    tire: TireParameters, car: QuarterCarParameters, scenario: Scenario, options: StepOptions
) -> str:
    """``main.c``: the scenario's torque program at the fixed step ``options.step``."""
    phases = ",\n".join(
        "    {" + ", ".join(_c_number(v) for v in row) + "}" + f" /* {p.label} */"
        for row, p in zip(phase_table(scenario), scenario.phases, strict=True)
    )
    return _DRIVER.substitute(
        scenario=scenario.name,
        step_ms=f"{1e3 * options.step:g}",
        scheme=scheme_description(options),
        parameters=parameters_source(tire, car, scenario),
        tire_names=", ".join(f'"{n}"' for n in model_parameter_names(tire)),
        car_names=", ".join(f'"{n}"' for n in car_parameter_names()),
        steps=step_count(scenario, options.step),
        n_phases=len(scenario.phases),
        step=_c_number(options.step),
        x0=", ".join(_c_number(v) for v in scenario.initial_state()),
        phases=phases,
    )


def bench_source(
    tire: TireParameters,
    car: QuarterCarParameters,
    scenario: Scenario,
    options: StepOptions | None = None,
) -> str:
    """``bench.c``: a timing loop at :data:`BENCH_STATE` and :data:`BENCH_TORQUES`."""
    options = options or StepOptions()
    return _BENCH.substitute(
        timing=TIMING_C,
        parameters=parameters_source(tire, car, scenario),
        state=", ".join(_c_number(v) for v in BENCH_STATE),
        TD=_c_number(BENCH_TORQUES[0]),
        TBmax=_c_number(BENCH_TORQUES[1]),
        step=_c_number(options.step),
        Fz=_c_number(car.m * car.g * math.cos(scenario.alpha)),
        rD=_c_number(car.r),
    )
