"""A co-simulation FMU (FMI 2.0) of a sampled system: a discrete state updated once per sample.

:class:`SampledModel` holds two CasADi Functions,

- ``init(u, p) -> s0``: the discrete state at the first sample, from the
  inputs and the parameters then;
- ``step(s, u, p) -> (s_next, y)``: one sample, the inputs held over it;

with the FMU's inputs u, outputs y and tunable parameters p as
:class:`~tmeasy_sym.fmu.models.Variable` objects, and the sample time.
:func:`build_sampled_fmu` generates their C, writes the wrapper
:data:`~tmeasy_sym.fmu.sampled_wrapper.SAMPLED_WRAPPER`, compiles it against
FMPy's FMI 2 headers and zips the FMU (:func:`tmeasy_sym.fmu.build.build_fmu`'s
way: under a temporary name, so a failed build leaves no file).

``fmi2DoStep(t, H)`` runs H/Ts samples (H a whole multiple of the sample
time Ts, else ``fmi2Error`` with a logged message); the outputs after it are
those of the last sample.  The discrete state (a controller's warm start, a
filter's covariance) lives in the FMU instance; ``fmi2Reset`` starts it
afresh from ``init`` at the next sample.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import uuid
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from ..codegen.generate import C_FLAGS
from ..errors import ParameterError
from .build import _numbers, checked_fmu_path, fmi2_headers, package_fmu
from .description import _variable
from .fmi2_common import TEMPLATE_PARTS
from .models import Variable
from .sampled_wrapper import SAMPLED_WRAPPER


@dataclass(frozen=True, slots=True, kw_only=True)
class SampledModel:
    """What a sampled-system FMU exposes and the Functions that compute it.

    Attributes
    ----------
    identifier : str
        The FMI modelIdentifier (the binary's name).
    description : str
    inputs, outputs, parameters : tuple of Variable
        The outputs' start values are what the FMU reports before its first sample.
    sample_s : float
        The sample time [s], fixed at build (the default experiment's step).
    init : casadi.Function
        ``(u, p) -> s0``.
    step : casadi.Function
        ``(s, u, p) -> (s_next, y)``, in the order of the variables.
    """

    identifier: str
    description: str
    inputs: tuple[Variable, ...]
    outputs: tuple[Variable, ...]
    parameters: tuple[Variable, ...]
    sample_s: float
    init: ca.Function
    step: ca.Function

    def check(self) -> None:
        """Raise :class:`ParameterError` where the Functions do not fit the variables."""
        nu, ny, n_p = len(self.inputs), len(self.outputs), len(self.parameters)
        ns = self.step.nnz_in(0)
        expected = {
            "init inputs": ([self.init.nnz_in(i) for i in range(2)], [nu, n_p]),
            "init output": ([self.init.nnz_out(0)], [ns]),
            "step inputs": ([self.step.nnz_in(i) for i in range(3)], [ns, nu, n_p]),
            "step outputs": ([self.step.nnz_out(i) for i in range(2)], [ns, ny]),
        }
        for what, (got, want) in expected.items():
            if got != want:
                raise ParameterError("model", self.identifier, f"{what} {got} must be {want}")
        names = [v.name for v in (*self.inputs, *self.outputs, *self.parameters)]
        if len(set(names)) != len(names):
            raise ParameterError("model", self.identifier, "has a variable name twice")
        if not self.sample_s > 0:
            raise ParameterError("sample_s", self.sample_s, "must be positive")
        for v in (*self.inputs, *self.parameters):
            if v.above is None:
                continue
            rule = f"{'>' if v.strict else '>='} {v.above:g}"
            if not math.isfinite(v.above):
                raise ParameterError(f"{v.name}.above", v.above, "must be finite")
            if not (v.start > v.above if v.strict else v.start >= v.above):
                raise ParameterError(f"{v.name}.start", v.start, f"must be {rule} (its bound)")


def sampled_guid(model: SampledModel, code: str) -> str:
    """A GUID from the model's variables, its sample time and the generated ``code``."""
    text = repr((model.identifier, model.inputs, model.outputs, model.parameters))
    digest = hashlib.sha256((text + repr(model.sample_s) + code).encode()).hexdigest()
    return "{" + str(uuid.UUID(digest[:32])) + "}"


def sampled_functions(model: SampledModel) -> list[ca.Function]:
    """``tm_init`` and ``tm_step``: the model's Functions under the wrapper's names."""
    init, step = model.init, model.step
    u, p = (ca.MX.sym(n, init.nnz_in(i)) for i, n in enumerate(("u", "p")))
    s = ca.MX.sym("s", step.nnz_in(0))
    tm_init = ca.Function("tm_init", [u, p], [init(u, p)], ["u", "p"], ["s"])
    s_next, y = step(s, u, p)
    tm_step = ca.Function("tm_step", [s, u, p], [s_next, y], ["s", "u", "p"], ["s_next", "y"])
    return [tm_init, tm_step]


def sampled_description(model: SampledModel, guid_text: str, stop_time: float = 100.0) -> str:
    """The XML text of modelDescription.xml (co-simulation only, no states)."""
    nu, ny = len(model.inputs), len(model.outputs)
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": model.identifier,
            "guid": guid_text,
            "description": model.description,
            "generationTool": f"tmeasy-sym (tmeasy fmu; sampled every {model.sample_s!r} s)",
            "variableNamingConvention": "flat",
            "numberOfEventIndicators": "0",
        },
    )
    ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": model.identifier,
            "canHandleVariableCommunicationStepSize": "true",
            "canGetAndSetFMUstate": "true",
            "canSerializeFMUstate": "true",
        },
    )
    variables = [*model.inputs, *model.outputs, *model.parameters]
    unit_defs = ET.SubElement(root, "UnitDefinitions")
    for unit in sorted({v.unit for v in variables if v.unit}):
        ET.SubElement(unit_defs, "Unit", {"name": unit})
    ET.SubElement(
        root,
        "DefaultExperiment",
        {"startTime": "0.0", "stopTime": repr(stop_time), "stepSize": repr(model.sample_s)},
    )
    mv = ET.SubElement(root, "ModelVariables")

    for i, v in enumerate(model.inputs):
        _variable(mv, v, i, "input", "continuous", unit=v.unit, start=repr(v.start))
    for i, v in enumerate(model.outputs):
        _variable(mv, v, nu + i, "output", "discrete", unit=v.unit)
    for i, v in enumerate(model.parameters):
        _variable(mv, v, nu + ny + i, "parameter", "tunable", initial="exact", unit=v.unit,
                  start=repr(v.start))  # fmt: skip
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    for i in range(ny):  # changed by doStep only: no direct feedthrough of an input
        ET.SubElement(outputs, "Unknown", {"index": str(nu + i + 1), "dependencies": ""})
    initial = ET.SubElement(structure, "InitialUnknowns")
    for i in range(ny):
        ET.SubElement(initial, "Unknown", {"index": str(nu + i + 1), "dependencies": ""})
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, "unicode") + "\n"


def sampled_source(model: SampledModel, functions: list[ca.Function], guid_text: str) -> str:
    """The text of ``fmu.c``."""
    settable = (*model.inputs, *model.parameters)
    return SAMPLED_WRAPPER.substitute(
        **TEMPLATE_PARTS,
        identifier=model.identifier,
        sample_s=repr(float(model.sample_s)),
        ns=functions[1].nnz_in(0),
        nu=len(model.inputs),
        ny=len(model.outputs),
        np=len(model.parameters),
        guid=guid_text,
        u_start=_numbers(v.start for v in model.inputs),
        y_start=_numbers(v.start for v in model.outputs),
        p_start=_numbers(v.start for v in model.parameters),
        set_names=", ".join(json.dumps(v.name) for v in settable),
        above=", ".join(
            "-HUGE_VAL" if v.above is None else repr(float(v.above)) for v in settable
        ),
        strict=", ".join("1" if v.strict else "0" for v in settable),
        sz_w=max(F.sz_w() for F in functions),
        sz_iw=max(F.sz_iw() for F in functions),
        sz_arg=max(max(F.sz_arg() for F in functions), 3),
        sz_res=max(max(F.sz_res() for F in functions), 2),
    )


def build_sampled_fmu(
    path: str | os.PathLike, model: SampledModel, *, flags: tuple[str, ...] = C_FLAGS
) -> Path:
    """Build the co-simulation FMU of ``model`` into ``path`` (a ``.fmu`` file); returns it.

    Raises :class:`ParameterError` when ``path`` cannot be written (checked
    before anything is built), the model's Functions do not fit its
    variables, FMPy or the compiler is missing; :class:`BuildError` when the
    compiler fails.
    """
    path = checked_fmu_path(path)
    model.check()
    headers = fmi2_headers()
    functions = sampled_functions(model)

    def texts(code: str) -> tuple[str, str]:
        guid_text = sampled_guid(model, code)
        return sampled_source(model, functions, guid_text), sampled_description(model, guid_text)

    return package_fmu(path, model.identifier, functions, texts, headers, flags)
