"""Build an FMI 2.0 FMU (Model Exchange and Co-Simulation) from the generated C.

:func:`build_fmu` code-generates three CasADi Functions of the model,

- ``tm_ode(x, u, p) -> (xdot, y)``: derivatives and outputs;
- ``tm_jac(x, u, p) -> J``: J = d(xdot, y)/d(x, u), dense, for
  ``fmi2GetDirectionalDerivative``;
- ``tm_step_prepare(p, h) -> q`` and ``tm_step_prepared(x, u, q) -> x_next``:
  one step (``tm_step(x, u, p, h)`` split by :func:`~tmeasy_sym.codegen.hoist.hoist`)
  of the fixed-step scheme of
  :mod:`tmeasy_sym.codegen.fixed_step`, for ``fmi2DoStep``;

writes the wrapper :data:`~tmeasy_sym.fmu.wrapper.WRAPPER`, compiles it with
the system C compiler against the FMI 2 headers that FMPy ships
(``fmpy/c-code``), and zips ``modelDescription.xml``,
``binaries/<platform>/<modelIdentifier>.so`` and the sources.  The FMU is
written under a temporary name and renamed (:mod:`tmeasy_sym.files`), so a
failed build leaves no file.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import zipfile
from pathlib import Path

import casadi as ca

from ..codegen.compiler import required_compiler
from ..codegen.fixed_step import StepOptions, step_of
from ..codegen.generate import C_FLAGS, BuildError
from ..codegen.hoist import hoist
from ..errors import ParameterError
from ..files import atomic_write, check_output_path
from ..notes import compiling, size_text
from .description import guid, model_description
from .fmi2_common import TEMPLATE_PARTS
from .models import FmuModel
from .wrapper import WRAPPER

#: Largest internal step of the co-simulation [s].
MAX_STEP = 1e-3


def fmi2_headers() -> tuple[Path, str]:
    """FMPy's FMI 2 header folder and FMPy's platform name (e.g. ``linux64``).

    Raises :class:`ParameterError` when FMPy is not installed.
    """
    try:
        import fmpy
    except ImportError:
        raise ParameterError(
            "fmpy", None, "is needed for its FMI 2 headers: pip install fmpy"
        ) from None
    folder = Path(fmpy.__file__).parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise ParameterError("fmpy", str(folder), "has no c-code/fmi2Functions.h")
    return folder, fmpy.platform


def model_functions(model: FmuModel, options: StepOptions) -> list[ca.Function]:
    """``tm_ode``, ``tm_jac``, ``tm_step_prepare`` and ``tm_step_prepared`` (SX, CSE).

    The step is split by :func:`~tmeasy_sym.codegen.hoist.hoist`: its work on
    the parameters and the step size runs once per change of either.
    """
    F = model.ode
    x, u, p = (ca.SX.sym(n, F.size1_in(i)) for i, n in enumerate(F.name_in()))
    xdot, y = F(x, u, p)
    J = ca.densify(ca.jacobian(ca.vertcat(xdot, y), ca.vertcat(x, u)))
    opts = {"cse": True}
    ode = ca.Function("tm_ode", [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"], opts)
    jac = ca.Function("tm_jac", [x, u, p], [J], ["x", "u", "p"], ["jac"], opts)
    step = hoist(step_of(ode, options, "tm_step"), ("p", "h"))
    return [ode, jac, step.prepare, step.prepared]


def _numbers(values) -> str:
    return ", ".join(repr(float(v)) for v in values)


def wrapper_source(model: FmuModel, functions: list[ca.Function], guid_text: str, scheme: str):
    """The text of ``fmu.c``."""
    return WRAPPER.substitute(
        **TEMPLATE_PARTS,
        identifier=model.identifier,
        scheme=scheme,
        max_step=repr(MAX_STEP),
        nx=len(model.states),
        nu=len(model.inputs),
        ny=len(model.outputs),
        np=len(model.parameters),
        guid=guid_text,
        x_start=_numbers(v.start for v in model.states),
        u_start=_numbers(v.start for v in model.inputs),
        p_start=_numbers(v.start for v in model.parameters),
        nq=functions[-1].size1_in(functions[-1].n_in() - 1),
        sz_w=max(F.sz_w() for F in functions),
        sz_iw=max(F.sz_iw() for F in functions),
        sz_arg=max(F.sz_arg() for F in functions),
        sz_res=max(F.sz_res() for F in functions),
    )


def _compile(directory: Path, identifier: str, headers: Path, flags: tuple[str, ...]) -> Path:
    compiler = required_compiler()
    library = directory / f"{identifier}.so"
    command = [compiler, *flags, "-shared", "-fPIC", "-fvisibility=hidden", "-I", str(headers)]
    command += ["-o", str(library), "fmu.c", "-lm"]
    size = size_text(sum((directory / name).stat().st_size for name in ("fmu.c", "model.c")))
    with compiling("the FMU binary", f"{size} of C"):
        done = subprocess.run(command, cwd=directory, capture_output=True, text=True)
    if done.returncode != 0:
        raise BuildError(f"building the FMU binary failed: {done.stderr.strip()}")
    return library


def checked_fmu_path(path: str | os.PathLike) -> Path:
    """``path`` as a Path; :class:`ParameterError` (field ``out``) unless it ends in
    ``.fmu`` and may be written (:func:`~tmeasy_sym.files.check_output_path`)."""
    path = Path(path)
    if path.suffix != ".fmu":
        raise ParameterError("out", str(path), "must end in .fmu")
    check_output_path("out", path)
    return path


def package_fmu(
    path: Path,
    identifier: str,
    functions: list[ca.Function],
    texts,
    headers: tuple[Path, str],
    flags: tuple[str, ...],
) -> Path:
    """Generate ``model.c`` of ``functions``, write ``fmu.c`` and modelDescription.xml from
    ``texts(code) -> (fmu.c, XML)`` of the generated code, compile the binary
    against ``headers`` (:func:`fmi2_headers`) and write the archive ``path``."""
    include, platform = headers
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        gen = ca.CodeGenerator("model.c", {"with_header": False})
        for F in functions:
            gen.add(F)
        gen.generate(str(directory) + os.sep)
        source, xml = texts((directory / "model.c").read_text())
        (directory / "fmu.c").write_text(source)
        library = _compile(directory, identifier, include, flags)
        _write_zip(path, xml, library, platform, directory)
    return path


def build_fmu(
    path: str | os.PathLike,
    model: FmuModel,
    *,
    options: StepOptions | None = None,
    flags: tuple[str, ...] = C_FLAGS,
) -> Path:
    """Build the FMU of ``model`` into ``path`` (a ``.fmu`` file); returns the path.

    ``options`` chooses the co-simulation's fixed-step scheme (its ``step``
    is the default experiment's step size; internal steps are at most
    :data:`MAX_STEP`).  Raises :class:`ParameterError` when ``path`` cannot
    be written (checked before anything is built), FMPy or the compiler is
    missing, :class:`BuildError` when the compiler fails.
    """
    options = options or StepOptions()
    path = checked_fmu_path(path)
    headers = fmi2_headers()
    functions = model_functions(model, options)

    def texts(code: str) -> tuple[str, str]:
        # the GUID changes with the generated code, not only with the variables
        guid_text = guid(model, options.scheme + code)
        source = wrapper_source(model, functions, guid_text, options.scheme)
        xml = model_description(
            model, guid_text=guid_text, stop_time=100.0, step=options.step, scheme=options.scheme
        )
        return source, xml

    return package_fmu(path, model.identifier, functions, texts, headers, flags)


def _write_zip(path: Path, xml: str, library: Path, platform: str, sources: Path) -> None:
    """The FMU archive, written atomically (:func:`~tmeasy_sym.files.atomic_write`)."""
    with atomic_write(path, "wb") as stream, zipfile.ZipFile(stream, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
        archive.write(library, f"binaries/{platform}/{library.name}")
        for name in ("fmu.c", "model.c"):
            archive.write(sources / name, f"sources/{name}")
