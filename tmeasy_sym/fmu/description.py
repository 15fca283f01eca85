"""``modelDescription.xml`` (FMI 2.0) of an :class:`~tmeasy_sym.fmu.models.FmuModel`.

Variables in value-reference order (states, derivatives, inputs, outputs,
parameters), so that the 1-based index of a variable is its value reference
plus one.  The dependencies of the ModelStructure are the structural
nonzeros of the CasADi Jacobian d(xdot, y)/d(x, u).
"""

from __future__ import annotations

import hashlib
import uuid
import xml.etree.ElementTree as ET

import casadi as ca

from .models import FmuModel, Variable


def derivative_unit(unit: str) -> str:
    """The unit of the time derivative: m -> m/s, m/s -> m/s^2."""
    if not unit:
        return "1/s"
    return unit[:-2] + "/s^2" if unit.endswith("/s") else f"{unit}/s"


def dependencies(model: FmuModel) -> list[list[int]]:
    """For each row of (xdot, y): the 1-based indices of the states and inputs it depends on."""
    x, u, p = (ca.SX.sym(n, model.ode.size1_in(i)) for i, n in enumerate("xup"))
    xdot, y = model.ode(x, u, p)
    pattern = ca.jacobian(ca.vertcat(xdot, y), ca.vertcat(x, u)).sparsity()
    nx = len(model.states)
    # column j is state j (index j + 1) or input j - nx (index 2 nx + (j - nx) + 1)
    index = [j + 1 if j < nx else nx + j + 1 for j in range(pattern.size2())]
    rows: list[list[int]] = [[] for _ in range(pattern.size1())]
    for r, c in zip(*pattern.get_triplet(), strict=True):
        rows[r].append(index[c])
    return [sorted(r) for r in rows]


def guid(model: FmuModel, extra: str = "") -> str:
    """A GUID from the model's variables and values and ``extra`` (the generated code)."""
    text = repr((model.identifier, model.states, model.inputs, model.outputs, model.parameters))
    digest = hashlib.sha256((text + str(model.ode) + extra).encode()).hexdigest()
    return "{" + str(uuid.UUID(digest[:32])) + "}"


def _variable(parent, v: Variable, vr: int, causality: str, variability: str, **real) -> None:
    attrs = {"name": v.name, "valueReference": str(vr), "causality": causality}
    attrs["variability"] = variability
    if "initial" in real:
        attrs["initial"] = real.pop("initial")
    if v.description:
        attrs["description"] = v.description
    element = ET.SubElement(parent, "ScalarVariable", attrs)
    values = {k: val for k, val in real.items() if val not in (None, "")}
    ET.SubElement(element, "Real", values)


def model_description(
    model: FmuModel, *, guid_text: str, stop_time: float, step: float, scheme: str
) -> str:
    """The XML text of modelDescription.xml."""
    nx, nu, ny = len(model.states), len(model.inputs), len(model.outputs)
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": model.identifier,
            "guid": guid_text,
            "description": model.description,
            "generationTool": f"tmeasy-sym (tmeasy fmu; co-simulation scheme {scheme})",
            "variableNamingConvention": "flat",
            "numberOfEventIndicators": "0",
        },
    )
    common = {
        "modelIdentifier": model.identifier,
        "providesDirectionalDerivative": "true",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
    }
    ET.SubElement(root, "ModelExchange", {**common, "completedIntegratorStepNotNeeded": "true"})
    ET.SubElement(
        root,
        "CoSimulation",
        {**common, "canHandleVariableCommunicationStepSize": "true"},
    )
    variables = [*model.states, *model.inputs, *model.outputs, *model.parameters]
    units = sorted(
        {v.unit for v in variables if v.unit} | {derivative_unit(v.unit) for v in model.states}
    )
    unit_defs = ET.SubElement(root, "UnitDefinitions")
    for unit in units:
        ET.SubElement(unit_defs, "Unit", {"name": unit})
    ET.SubElement(
        root,
        "DefaultExperiment",
        {"startTime": "0.0", "stopTime": repr(stop_time), "stepSize": repr(step)},
    )
    mv = ET.SubElement(root, "ModelVariables")
    for i, v in enumerate(model.states):
        _variable(
            mv, v, i, "local", "continuous", initial="exact", unit=v.unit, start=repr(v.start)
        )
    for i, v in enumerate(model.states):
        d = Variable(name=f"der({v.name})", description=f"time derivative of {v.name}")
        _variable(
            mv,
            d,
            nx + i,
            "local",
            "continuous",
            derivative=str(i + 1),
            unit=derivative_unit(v.unit),
        )
    for i, v in enumerate(model.inputs):
        _variable(mv, v, 2 * nx + i, "input", "continuous", unit=v.unit, start=repr(v.start))
    for i, v in enumerate(model.outputs):
        _variable(mv, v, 2 * nx + nu + i, "output", "continuous", unit=v.unit)
    for i, v in enumerate(model.parameters):
        _variable(
            mv,
            v,
            2 * nx + nu + ny + i,
            "parameter",
            "tunable",
            initial="exact",
            unit=v.unit,
            start=repr(v.start),
        )
    _structure(root, model, dependencies(model))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, "unicode") + "\n"


def _structure(root, model: FmuModel, deps: list[list[int]]) -> None:
    nx, nu = len(model.states), len(model.inputs)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [(2 * nx + nu + k + 1, deps[nx + k]) for k in range(len(model.outputs))]
    derivatives = [(nx + i + 1, deps[i]) for i in range(nx)]
    for tag, unknowns in (("Outputs", outputs), ("Derivatives", derivatives)):
        element = ET.SubElement(structure, tag)
        for index, dep in unknowns:
            attrs = {"index": str(index), "dependencies": " ".join(map(str, dep))}
            ET.SubElement(element, "Unknown", attrs)
    # no dependencies: at initialization they depend on every known, parameters too
    initial = ET.SubElement(structure, "InitialUnknowns")
    for index, _ in sorted(derivatives + outputs):
        ET.SubElement(initial, "Unknown", {"index": str(index)})
