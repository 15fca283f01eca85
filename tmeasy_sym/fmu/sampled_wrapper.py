"""The FMI 2.0 co-simulation wrapper C of a sampled system (:mod:`tmeasy_sym.fmu.sampled`).

:data:`SAMPLED_WRAPPER` is a ``string.Template`` of ``fmu.c``; the generated
code (``model.c``: ``tm_init(u, p) -> s`` and ``tm_step(s, u, p) -> (s_next, y)``
in CasADi's calling convention) is included into it, so the binary exports
only the fmi2 functions.  Value references: inputs ``[0, NU)``, outputs
``[NU, NU + NY)``, then parameters, in the order of
:class:`~tmeasy_sym.fmu.sampled.SampledModel`.  The discrete state s lives in
the instance: ``fmi2Reset`` and a new instance start from ``tm_init`` at the
first sample; ``fmi2GetFMUstate`` copies it.

The FMI 2.0 functions every wrapper shares are :mod:`tmeasy_sym.fmu.fmi2_common`'s,
filled in at their placeholders (``$fmi2_info``, ``$fmi2_state``, ...).
"""

from __future__ import annotations

from string import Template

SAMPLED_WRAPPER = Template(r"""/* fmu.c: FMI 2.0 Co-Simulation of the sampled system "$identifier".
 * Written by tmeasy-sym (tmeasy fmu); the model functions are CasADi's code.
 * One call of tm_step per sample of $sample_s s; a communication step must be a
 * whole number of samples (the inputs held over it).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#include "model.c"

#define NS $ns
#define NU $nu
#define NY $ny
#define NP $np
#define VR_Y (NU)
#define VR_P (NU + NY)
#define NVR (NU + NY + NP)
#define SAMPLE $sample_s
#define GUID "$guid"
#define SZ_ARG $sz_arg
#define SZ_RES $sz_res

static const double U_START[NU] = {$u_start};
static const double Y_START[NY] = {$y_start};
static const double P_START[NP] = {$p_start};
/* The settable variables (inputs, then parameters): names and the bound each must keep
 * (value > ABOVE where STRICT, value >= ABOVE otherwise; -HUGE_VAL for none). */
static const char *SET_NAMES[NU + NP] = {$set_names};
static const double ABOVE[NU + NP] = {$above};
static const int STRICT[NU + NP] = {$strict};

typedef struct {
  double time, s[NS], s_next[NS], u[NU], y[NY], p[NP];
  long samples; /* samples run since the start; 0: the first one starts from tm_init */
  int logging;
  fmi2Type type;
  fmi2String name;
  const fmi2CallbackFunctions *cb;
  casadi_real w[$sz_w + 1];
  casadi_int iw[$sz_iw + 1];
} Instance;

static void logmsg(Instance *c, fmi2Status status, const char *message) {
  if (c->cb && c->cb->logger)
    c->cb->logger(c->cb->componentEnvironment, c->name, status,
                  status == fmi2OK ? "logAll" : "logStatusError", "%s", message);
}

static void reset(Instance *c) {
  c->time = 0.0;
  c->samples = 0;
  memset(c->s, 0, sizeof c->s);
  memcpy(c->u, U_START, sizeof c->u);
  memcpy(c->y, Y_START, sizeof c->y);
  memcpy(c->p, P_START, sizeof c->p);
}

/* One sample: tm_init at the first one, then tm_step on the held inputs. */
static fmi2Status sample(Instance *c) {
  const casadi_real *arg[SZ_ARG];
  casadi_real *res[SZ_RES];
  if (c->samples == 0) {
    arg[0] = c->u; arg[1] = c->p;
    res[0] = c->s;
    if (tm_init(arg, res, c->iw, c->w, 0)) {
      logmsg(c, fmi2Error, "tm_init failed");
      return fmi2Error;
    }
  }
  arg[0] = c->s; arg[1] = c->u; arg[2] = c->p;
  res[0] = c->s_next; res[1] = c->y;
  if (tm_step(arg, res, c->iw, c->w, 0)) {
    logmsg(c, fmi2Error, "tm_step failed");
    return fmi2Error;
  }
  memcpy(c->s, c->s_next, sizeof c->s);
  c->samples += 1;
  return fmi2OK;
}

$fmi2_info

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
  Instance *c;
  (void)location; (void)visible;
  if (type != fmi2CoSimulation) {
    if (cb && cb->logger)
      cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                 "%s", "this FMU is for co-simulation only");
    return NULL;
  }
  if (!guid || strcmp(guid, GUID)) return NULL;
  c = calloc(1, sizeof *c);
  if (!c) return NULL;
  c->name = name;
  c->type = type;
  c->cb = cb;
  c->logging = logging;
  reset(c);
  return c;
}

$fmi2_lifecycle

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
  Instance *c = (Instance *)comp;
  size_t i;
  for (i = 0; i < n; ++i) {
    fmi2ValueReference r = vr[i];
    if (r < VR_Y) value[i] = c->u[r];
    else if (r < VR_P) value[i] = c->y[r - VR_Y];
    else if (r < NVR) value[i] = c->p[r - VR_P];
    else { logmsg(c, fmi2Error, "unknown value reference"); return fmi2Error; }
  }
  return fmi2OK;
}

/* 0 when the settable variable k may take v, else 1 with a logged message. */
static int refused_value(Instance *c, size_t k, double v) {
  char text[200];
  if (!isfinite(v)) {
    snprintf(text, sizeof text, "%s = %.17g: must be finite", SET_NAMES[k], v);
  } else if (STRICT[k] ? !(v > ABOVE[k]) : !(v >= ABOVE[k])) {
    snprintf(text, sizeof text, "%s = %.17g: must be %s %.17g", SET_NAMES[k], v,
             STRICT[k] ? ">" : ">=", ABOVE[k]);
  } else {
    return 0;
  }
  logmsg(c, fmi2Error, text);
  return 1;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
  Instance *c = (Instance *)comp;
  size_t i;
  for (i = 0; i < n; ++i) {
    fmi2ValueReference r = vr[i];
    size_t k;
    if (r < VR_Y) k = r;
    else if (r >= VR_P && r < NVR) k = NU + (r - VR_P);
    else { logmsg(c, fmi2Error, "value reference cannot be set"); return fmi2Error; }
    if (refused_value(c, k, value[i])) return fmi2Error; /* the variable keeps its value */
    if (r < VR_Y) c->u[r] = value[i];
    else c->p[r - VR_P] = value[i];
  }
  return fmi2OK;
}

$fmi2_state

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference k[], size_t nk,
                                        const fmi2Real dk[], fmi2Real du[]) {
  (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
  logmsg((Instance *)c, fmi2Error, "directional derivatives are not provided");
  return fmi2Error;
}

$fmi2_no_io_derivatives

/* A communication step of n samples (n >= 0 whole): n calls of tm_step, inputs held. */
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real H, fmi2Boolean no_set_prior) {
  Instance *c = (Instance *)comp;
  double ratio;
  long k, n;
  (void)no_set_prior;
  if (!(H >= 0.0)) { logmsg(c, fmi2Error, "negative communication step"); return fmi2Error; }
  ratio = H / SAMPLE;
  n = (long)floor(ratio + 0.5);
  if (fabs(ratio - (double)n) > 1e-9 * (ratio > 1.0 ? ratio : 1.0)) {
    char text[160];
    snprintf(text, sizeof text,
             "the communication step %.17g s is not a multiple of the sample time %.17g s",
             (double)H, (double)SAMPLE);
    logmsg(c, fmi2Error, text);
    return fmi2Error;
  }
  for (k = 0; k < n; ++k)
    if (sample(c)) return fmi2Error;
  c->time = t + H;
  return fmi2OK;
}

$fmi2_status
""")
