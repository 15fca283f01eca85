"""The FMI 2.0 C that every wrapper of :mod:`tmeasy_sym.fmu` shares.

The wrappers (:mod:`~tmeasy_sym.fmu.wrapper`, :mod:`~tmeasy_sym.fmu.sampled_wrapper`)
are ``string.Template`` texts with a placeholder per part (``$fmi2_state``, ...);
:data:`TEMPLATE_PARTS` fills them.  Each part needs of the wrapper an ``Instance``
struct with ``time`` and ``logging``, ``logmsg(Instance *, fmi2Status, const char *)``
and, for :data:`LIFECYCLE`, ``reset(Instance *)``.
"""

from __future__ import annotations

#: fmi2GetTypesPlatform, fmi2GetVersion and fmi2SetDebugLogging.
INFO = r"""
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
  (void)n; (void)categories;
  ((Instance *)c)->logging = on;
  return fmi2OK;
}
""".strip("\n")

#: fmi2FreeInstance to fmi2Reset (the wrapper's ``reset(Instance *)`` starts the instance afresh).
LIFECYCLE = r"""
void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
  (void)tolerance_defined; (void)tol; (void)stop_defined; (void)stop;
  ((Instance *)c)->time = start;
  return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { reset((Instance *)c); return fmi2OK; }
""".strip("\n")

#: No Integer, Boolean or String variables; the FMU state as a copy of the ``Instance``.
STATE = r"""
#define NO_VARIABLES(kind, type)                                                       \
  fmi2Status fmi2Get##kind(fmi2Component c, const fmi2ValueReference vr[], size_t n,     \
                           type value[]) {                                               \
    (void)vr; (void)value;                                                               \
    if (n) logmsg((Instance *)c, fmi2Error, "no " #kind " variables");                  \
    return n ? fmi2Error : fmi2OK;                                                       \
  }                                                                                      \
  fmi2Status fmi2Set##kind(fmi2Component c, const fmi2ValueReference vr[], size_t n,     \
                           const type value[]) {                                         \
    (void)vr; (void)value;                                                               \
    if (n) logmsg((Instance *)c, fmi2Error, "no " #kind " variables");                  \
    return n ? fmi2Error : fmi2OK;                                                       \
  }
NO_VARIABLES(Integer, fmi2Integer)
NO_VARIABLES(Boolean, fmi2Boolean)
NO_VARIABLES(String, fmi2String)

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
  Instance *copy = *state ? (Instance *)*state : malloc(sizeof *copy);
  if (!copy) return fmi2Error;
  memcpy(copy, comp, sizeof *copy);
  *state = copy;
  return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
  memcpy(comp, state, sizeof(Instance));
  return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
  (void)comp;
  free(*state);
  *state = NULL;
  return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
  (void)c; (void)s;
  *size = sizeof(Instance);
  return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[], size_t n) {
  if (n < sizeof(Instance)) {
    logmsg((Instance *)c, fmi2Error, "buffer too small");
    return fmi2Error;
  }
  memcpy(bytes, s, sizeof(Instance));
  return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t n,
                                   fmi2FMUstate *s) {
  if (n != sizeof(Instance)) {
    logmsg((Instance *)c, fmi2Error, "wrong state size");
    return fmi2Error;
  }
  return fmi2GetFMUstate((fmi2Component)bytes, s);
}
""".strip("\n")

#: Co-simulation's input and output derivatives: none.
NO_IO_DERIVATIVES = r"""
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  (void)vr; (void)order; (void)value;
  if (n) logmsg((Instance *)c, fmi2Error, "input derivatives are not supported");
  return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real value[]) {
  (void)vr; (void)order; (void)value;
  if (n) logmsg((Instance *)c, fmi2Error, "output derivatives are not supported");
  return n ? fmi2Error : fmi2OK;
}
""".strip("\n")

#: fmi2CancelStep and the status queries (the last successful time is the instance's).
STATUS = r"""
fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
  (void)c; (void)s; *value = fmi2OK; return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
  Instance *inst = (Instance *)c;
  if (s == fmi2LastSuccessfulTime) { *value = inst->time; return fmi2OK; }
  return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
  (void)c; (void)s; (void)value; return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
  (void)c; (void)s; (void)value; return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
  (void)c; (void)s; (void)value; return fmi2Discard;
}
""".strip("\n")

#: The placeholders of the wrappers' templates and their text.
TEMPLATE_PARTS = {
    "fmi2_info": INFO,
    "fmi2_lifecycle": LIFECYCLE,
    "fmi2_state": STATE,
    "fmi2_no_io_derivatives": NO_IO_DERIVATIVES,
    "fmi2_status": STATUS,
}
