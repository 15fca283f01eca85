"""The FMI 2.0 wrapper C of the FMUs (Model Exchange and Co-Simulation in one binary).

:data:`WRAPPER` is a ``string.Template`` of ``fmu.c``; the generated model
(``model.c``: ``tm_ode``, ``tm_jac``, ``tm_step_prepare`` and
``tm_step_prepared`` in CasADi's calling
convention) is included into it, so the binary exports only the fmi2
functions.  Value references: states ``[0, NX)``, their derivatives
``[NX, 2 NX)``, inputs, outputs, then parameters, in the order of
:class:`~tmeasy_sym.fmu.models.FmuModel`.

The FMI 2.0 functions every wrapper shares are :mod:`tmeasy_sym.fmu.fmi2_common`'s,
filled in at their placeholders (``$fmi2_info``, ``$fmi2_state``, ...).
"""

from __future__ import annotations

from string import Template

WRAPPER = Template(r"""/* fmu.c: FMI 2.0 Model Exchange and Co-Simulation of "$identifier".
 * Written by tmeasy-sym (tmeasy fmu); the model functions are CasADi's code.
 * Co-simulation integrates with the fixed-step scheme "$scheme", at most
 * $max_step s per internal step (the communication step is split evenly).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#include "model.c"

#define NX $nx
#define NU $nu
#define NY $ny
#define NP $np
#define VR_DER (NX)
#define VR_U (2 * NX)
#define VR_Y (2 * NX + NU)
#define VR_P (2 * NX + NU + NY)
#define NVR (2 * NX + NU + NY + NP)
#define MAX_STEP $max_step
#define GUID "$guid"
#define NJAC ((NX + NY) * (NX + NU))
#define SZ_ARG $sz_arg
#define SZ_RES $sz_res
#define NQ $nq

static const double X_START[NX] = {$x_start};
static const double U_START[NU] = {$u_start};
static const double P_START[NP] = {$p_start};

typedef struct {
  double time, x[NX], u[NU], p[NP], dx[NX], y[NY], jac[NJAC];
  double q[NQ], q_h; /* the step's fixed part, for the parameters p and the step q_h */
  int dirty, jac_dirty, q_dirty, logging;
  fmi2Type type;
  fmi2String name;
  const fmi2CallbackFunctions *cb;
  casadi_real w[$sz_w + 1];
  casadi_int iw[$sz_iw + 1];
} Instance;

static void logmsg(Instance *c, fmi2Status status, const char *message) {
  if (c->cb && c->cb->logger)
    c->cb->logger(c->cb->componentEnvironment, c->name, status, "error", "%s", message);
}

static fmi2Status evaluate(Instance *c) {
  const casadi_real *arg[SZ_ARG] = {c->x, c->u, c->p};
  casadi_real *res[SZ_RES] = {c->dx, c->y};
  if (!c->dirty) return fmi2OK;
  if (tm_ode(arg, res, c->iw, c->w, 0)) {
    logmsg(c, fmi2Error, "tm_ode failed");
    return fmi2Error;
  }
  c->dirty = 0;
  return fmi2OK;
}

static fmi2Status jacobian(Instance *c) {
  const casadi_real *arg[SZ_ARG] = {c->x, c->u, c->p};
  casadi_real *res[SZ_RES] = {c->jac};
  if (!c->jac_dirty) return fmi2OK;
  if (tm_jac(arg, res, c->iw, c->w, 0)) {
    logmsg(c, fmi2Error, "tm_jac failed");
    return fmi2Error;
  }
  c->jac_dirty = 0;
  return fmi2OK;
}

static void changed(Instance *c) { c->dirty = c->jac_dirty = 1; }

static void reset(Instance *c) {
  c->time = 0.0;
  memcpy(c->x, X_START, sizeof c->x);
  memcpy(c->u, U_START, sizeof c->u);
  memcpy(c->p, P_START, sizeof c->p);
  c->q_dirty = 1;
  changed(c);
}

$fmi2_info

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
  Instance *c;
  (void)location; (void)visible;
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
    if (r < VR_DER) value[i] = c->x[r];
    else if (r < VR_U) { if (evaluate(c)) return fmi2Error; value[i] = c->dx[r - VR_DER]; }
    else if (r < VR_Y) value[i] = c->u[r - VR_U];
    else if (r < VR_P) { if (evaluate(c)) return fmi2Error; value[i] = c->y[r - VR_Y]; }
    else if (r < NVR) value[i] = c->p[r - VR_P];
    else { logmsg(c, fmi2Error, "unknown value reference"); return fmi2Error; }
  }
  return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
  Instance *c = (Instance *)comp;
  size_t i;
  for (i = 0; i < n; ++i) {
    fmi2ValueReference r = vr[i];
    if (r < VR_DER) c->x[r] = value[i];
    else if (r >= VR_U && r < VR_Y) c->u[r - VR_U] = value[i];
    else if (r >= VR_P && r < NVR) c->p[r - VR_P] = value[i], c->q_dirty = 1;
    else { logmsg(c, fmi2Error, "value reference cannot be set"); return fmi2Error; }
  }
  changed(c);
  return fmi2OK;
}

$fmi2_state

/* d unknown = J d known, J = d(xdot, y)/d(x, u) from the CasADi Jacobian (column major). */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference unknown[],
                                        size_t n_unknown, const fmi2ValueReference known[],
                                        size_t n_known, const fmi2Real dknown[],
                                        fmi2Real dunknown[]) {
  Instance *c = (Instance *)comp;
  size_t i, j;
  if (jacobian(c)) return fmi2Error;
  for (i = 0; i < n_unknown; ++i) {
    long row;
    fmi2ValueReference r = unknown[i];
    if (r >= VR_DER && r < VR_U) row = (long)(r - VR_DER);
    else if (r >= VR_Y && r < VR_P) row = NX + (long)(r - VR_Y);
    else { logmsg(c, fmi2Error, "unknown must be a derivative or an output"); return fmi2Error; }
    dunknown[i] = 0.0;
    for (j = 0; j < n_known; ++j) {
      long col;
      fmi2ValueReference k = known[j];
      if (k < VR_DER) col = (long)k;
      else if (k >= VR_U && k < VR_Y) col = NX + (long)(k - VR_U);
      else { logmsg(c, fmi2Error, "known must be a state or an input"); return fmi2Error; }
      dunknown[i] += c->jac[col * (NX + NY) + row] * dknown[j];
    }
  }
  return fmi2OK;
}

/* Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
  (void)c;
  info->newDiscreteStatesNeeded = fmi2False;
  info->terminateSimulation = fmi2False;
  info->nominalsOfContinuousStatesChanged = fmi2False;
  info->valuesOfContinuousStatesChanged = fmi2False;
  info->nextEventTimeDefined = fmi2False;
  info->nextEventTime = 0.0;
  return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set_prior,
                                       fmi2Boolean *enter_event, fmi2Boolean *terminate) {
  (void)c; (void)no_set_prior;
  *enter_event = fmi2False;
  *terminate = fmi2False;
  return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
  ((Instance *)c)->time = time;
  return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t n) {
  Instance *c = (Instance *)comp;
  if (n != NX) { logmsg(c, fmi2Error, "wrong number of states"); return fmi2Error; }
  memcpy(c->x, x, sizeof c->x);
  changed(c);
  return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t n) {
  Instance *c = (Instance *)comp;
  if (n != NX) { logmsg(c, fmi2Error, "wrong number of states"); return fmi2Error; }
  if (evaluate(c)) return fmi2Error;
  memcpy(dx, c->dx, sizeof c->dx);
  return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real indicators[], size_t n) {
  (void)c; (void)indicators;
  return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t n) {
  Instance *c = (Instance *)comp;
  if (n != NX) { logmsg(c, fmi2Error, "wrong number of states"); return fmi2Error; }
  memcpy(x, c->x, sizeof c->x);
  return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominal[], size_t n) {
  size_t i;
  (void)c;
  for (i = 0; i < n; ++i) nominal[i] = 1.0;
  return fmi2OK;
}

/* Co-Simulation: the fixed-step scheme over the communication step, inputs held. */
$fmi2_no_io_derivatives

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real H, fmi2Boolean no_set_prior) {
  Instance *c = (Instance *)comp;
  const casadi_real *arg[SZ_ARG];
  casadi_real *res[SZ_RES], next[NX];
  double h;
  long k, n;
  (void)no_set_prior;
  if (!(H >= 0.0)) { logmsg(c, fmi2Error, "negative communication step"); return fmi2Error; }
  n = (long)ceil(H / MAX_STEP - 1e-9);
  if (n < 1) n = 1;
  h = H / (double)n;
  if (H > 0.0 && (c->q_dirty || h != c->q_h)) {
    arg[0] = c->p; arg[1] = &h;
    res[0] = c->q;
    if (tm_step_prepare(arg, res, c->iw, c->w, 0)) {
      logmsg(c, fmi2Error, "tm_step_prepare failed");
      return fmi2Error;
    }
    c->q_h = h;
    c->q_dirty = 0;
  }
  arg[0] = c->x; arg[1] = c->u; arg[2] = c->q;
  res[0] = next;
  for (k = 0; k < n && H > 0.0; ++k) {
    if (tm_step_prepared(arg, res, c->iw, c->w, 0)) {
      logmsg(c, fmi2Error, "tm_step_prepared failed");
      return fmi2Error;
    }
    memcpy(c->x, next, sizeof next);
  }
  c->time = t + H;
  changed(c);
  return fmi2OK;
}

$fmi2_status
""")
