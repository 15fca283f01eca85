"""A small AST mutation runner for the model modules (not part of CI).

Each mutant is one small change of one model module: an arithmetic operator
swapped (+ <-> -, * <-> /), a comparison negated (< -> >=, <= -> >, ...),
a numeric constant c replaced by 2c or 0 (1 for c = 0), ``fmax`` <-> ``fmin``,
or a term dropped (``a + b`` -> ``a`` or ``b``, ``a - b`` -> ``a`` or ``-b``,
``a * b`` -> ``a`` or ``b``).  The mutated module is written in place in a
temporary COPY of the repository (the working tree is never touched), and the
tests mapped to that module run there with ``pytest -x -q`` and a timeout.
A mutant is *killed* when the tests fail, *survived* when they pass, and
*timeout* when they run past the limit.

Usage::

    python tools/mutation.py --modules characteristic load --max-mutants 40
    python tools/mutation.py --repo PATH_TO_OTHER_CHECKOUT --json out.json

Run it with the project's virtual environment (its python runs the tests);
the copy is put first on ``PYTHONPATH`` so that an editable install of the
working tree does not shadow the mutated module.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

#: module key -> (path in the repository, test files or folders run for it).
#: A test path that does not exist in the checkout is left out, so the same
#: map serves an older checkout without the newer test files.
_MODEL_TESTS = (
    "tests/unit/test_characteristic.py",
    "tests/unit/test_combined.py",
    "tests/unit/test_dynamics.py",
    "tests/unit/test_smooth.py",
    "tests/unit/test_functions.py",
    "tests/unit/test_derivatives.py",
    "tests/unit/test_reference_model.py",
)
_CAR_TESTS = (
    *_MODEL_TESTS,
    "tests/unit/test_codegen.py",
    "tests/unit/test_reference_car.py",
    "tests/integration/test_hill.py",
)
MODULES: dict[str, tuple[str, tuple[str, ...]]] = {
    "characteristic": ("tmeasy_sym/model/characteristic.py", _MODEL_TESTS),
    "load": ("tmeasy_sym/model/load.py", _MODEL_TESTS),
    "combined": ("tmeasy_sym/model/combined.py", _MODEL_TESTS),
    "smooth": ("tmeasy_sym/model/smooth.py", _MODEL_TESTS),
    "dynamics": ("tmeasy_sym/model/dynamics.py", _MODEL_TESTS),
    "wheel": ("tmeasy_sym/model/wheel.py", _CAR_TESTS),
    "quarter_car": ("tmeasy_sym/model/quarter_car.py", _CAR_TESTS),
    "vertical_car": (
        "tmeasy_sym/model/vertical_car.py",
        (
            "tests/unit/test_contact_normal_force.py",
            "tests/unit/test_vertical_car.py",
            "tests/unit/test_reference_car.py",
            "tests/integration/test_vertical_hill.py",
            "tests/integration/test_vertical_liftoff.py",
        ),
    ),
    "transcription": (
        "ocp/problems/braking/transcription.py",
        (
            "tests/unit/test_ocp_problem.py",
            "tests/unit/test_ocp_transcription.py",
            "tests/unit/test_ocp_bound_terms.py",
            "tests/integration/test_reference_ocp_replay.py",
            # test_ocp_braking's solves add about a minute per mutant on a shared
            # machine; the unit tests and the IDAS replay carry the transcription.
        ),
    ),
}

_IGNORE = shutil.ignore_patterns(
    ".git", ".venv", "__pycache__", "*.egg-info", ".pytest_cache", ".ruff_cache", "build", "out"
)
_OP_SWAP = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
_CMP_NEG = {
    ast.Lt: ast.GtE,
    ast.GtE: ast.Lt,
    ast.LtE: ast.Gt,
    ast.Gt: ast.LtE,
    ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq,
}
_SYMBOL = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.Lt: "<",
    ast.GtE: ">=",
    ast.LtE: "<=",
    ast.Gt: ">",
    ast.Eq: "==",
    ast.NotEq: "!=",
}


@dataclass(frozen=True, slots=True, kw_only=True)
class Mutant:
    """One mutation: the ``index``-th node of ``ast.walk`` and what to do with it."""

    module: str
    index: int
    kind: str
    line: int
    column: int
    description: str


@dataclass(frozen=True, slots=True, kw_only=True)
class Outcome:
    """Result of running the mapped tests on one mutant."""

    mutant: Mutant
    status: str  # "killed", "survived", "timeout"
    seconds: float


def _docstring_nodes(tree: ast.AST) -> set[int]:
    """ids of the docstring constants (not mutated)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.FunctionDef | ast.ClassDef) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                out.add(id(first.value))
    return out


def _variants(node: ast.AST, skip: set[int]) -> list[tuple[str, str]]:
    """(kind, description) of every mutation of one node."""
    out: list[tuple[str, str]] = []
    if isinstance(node, ast.BinOp) and type(node.op) in _OP_SWAP:
        a, b = _SYMBOL[type(node.op)], _SYMBOL[_OP_SWAP[type(node.op)]]
        out.append(("swap", f"{a} -> {b}"))
        if isinstance(node.op, ast.Add | ast.Sub | ast.Mult):
            out.append(("keep_left", f"drop right operand of {a}"))
            right = "right" if not isinstance(node.op, ast.Sub) else "-right"
            out.append(("keep_right", f"drop left operand of {a} (keep {right})"))
    elif isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _CMP_NEG:
        a, b = _SYMBOL[type(node.ops[0])], _SYMBOL[_CMP_NEG[type(node.ops[0])]]
        out.append(("negate", f"{a} -> {b}"))
    elif (
        isinstance(node, ast.Constant)
        and id(node) not in skip
        and isinstance(node.value, int | float)
        and not isinstance(node.value, bool)
    ):
        if node.value == 0:
            out.append(("const_one", "0 -> 1"))
        else:
            out.append(("const_double", f"{node.value!r} -> {2 * node.value!r}"))
            out.append(("const_zero", f"{node.value!r} -> 0"))
    elif isinstance(node, ast.Attribute) and node.attr in ("fmax", "fmin"):
        other = "fmin" if node.attr == "fmax" else "fmax"
        out.append(("minmax", f"{node.attr} -> {other}"))
    return out


def enumerate_mutants(module: str, source: str) -> list[Mutant]:
    """All mutants of one module's source, in a fixed order."""
    tree = ast.parse(source)
    skip = _docstring_nodes(tree)
    mutants = []
    for index, node in enumerate(ast.walk(tree)):
        for kind, description in _variants(node, skip):
            mutants.append(
                Mutant(
                    module=module,
                    index=index,
                    kind=kind,
                    line=getattr(node, "lineno", 0),
                    column=getattr(node, "col_offset", 0) + 1,
                    description=description,
                )
            )
    return mutants


def _replace_child(tree: ast.AST, old: ast.AST, new: ast.AST) -> None:
    for parent in ast.walk(tree):
        for name, value in ast.iter_fields(parent):
            if value is old:
                setattr(parent, name, new)
                return
            if isinstance(value, list):
                for i, item in enumerate(value):
                    if item is old:
                        value[i] = new
                        return
    raise LookupError("node without parent")


def apply_mutant(source: str, mutant: Mutant) -> str:
    """The module's source with ``mutant`` applied (comments are not kept)."""
    tree = ast.parse(source)
    node = list(ast.walk(tree))[mutant.index]
    kind = mutant.kind
    if kind == "swap":
        node.op = _OP_SWAP[type(node.op)]()
    elif kind == "keep_left":
        _replace_child(tree, node, node.left)
    elif kind == "keep_right":
        right = node.right
        if isinstance(node.op, ast.Sub):
            right = ast.UnaryOp(op=ast.USub(), operand=right)
        _replace_child(tree, node, right)
    elif kind == "negate":
        node.ops = [_CMP_NEG[type(node.ops[0])]()]
    elif kind == "const_one":
        node.value = 1
    elif kind == "const_double":
        node.value = 2 * node.value
    elif kind == "const_zero":
        node.value = 0
    elif kind == "minmax":
        node.attr = "fmin" if node.attr == "fmax" else "fmax"
    else:
        raise ValueError(f"unknown mutation kind {kind!r}")
    return ast.unparse(ast.fix_missing_locations(tree))


def _run_tests(copy: Path, tests: list[str], timeout: float) -> tuple[str, float]:
    env = dict(os.environ, PYTHONPATH=str(copy), PYTHONDONTWRITEBYTECODE="1")
    command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    start = time.perf_counter()
    try:
        done = subprocess.run(
            command, cwd=copy, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - start
    status = "survived" if done.returncode == 0 else "killed"
    return status, time.perf_counter() - start


def _check_copy_is_used(copy: Path, module_path: str) -> None:
    """Fail loudly if the copy's module is not the one Python imports there."""
    dotted = module_path.removesuffix(".py").replace("/", ".")
    probe = f"import {dotted} as m; print(m.__file__)"
    env = dict(os.environ, PYTHONPATH=str(copy))
    out = subprocess.run(
        [sys.executable, "-c", probe], cwd=copy, env=env, capture_output=True, text=True
    )
    if not out.stdout.strip().startswith(str(copy)):
        raise SystemExit(f"the copy's {module_path} is not imported ({out.stdout or out.stderr})")


def run_module(key: str, args, copies: list[Path]) -> list[Outcome]:
    """Baseline, then every selected mutant of one module; returns the outcomes."""
    module_path, test_paths = MODULES[key]
    tests = [t for t in test_paths if (copies[0] / t).exists()]
    source = (copies[0] / module_path).read_text()
    mutants = enumerate_mutants(key, source)
    if args.max_mutants and len(mutants) > args.max_mutants:
        mutants = sorted(
            random.Random(f"{args.seed}:{key}").sample(mutants, args.max_mutants),
            key=lambda m: (m.line, m.index, m.kind),
        )
    _check_copy_is_used(copies[0], module_path)
    status, base = _run_tests(copies[0], tests, timeout=args.baseline_timeout)
    if status != "survived":
        print(f"{key}: skipped, the unmutated tests do not pass in the copy ({status})")
        return []
    timeout = args.timeout_factor * base + 10.0
    print(f"{key}: {len(mutants)} mutants, baseline {base:.1f} s, timeout {timeout:.0f} s")
    free = list(copies)

    def one(mutant: Mutant) -> Outcome:
        copy = free.pop()
        try:
            (copy / module_path).write_text(apply_mutant(source, mutant))
            status, seconds = _run_tests(copy, tests, timeout)
        finally:
            (copy / module_path).write_text(source)
            free.append(copy)
        outcome = Outcome(mutant=mutant, status=status, seconds=seconds)
        where = f"{module_path}:{mutant.line}:{mutant.column}"
        print(f"  {status:8s} {where} {mutant.description}", flush=True)
        return outcome

    with ThreadPoolExecutor(max_workers=len(copies)) as pool:
        return list(pool.map(one, mutants))


def report(results: dict[str, list[Outcome]]) -> str:
    """Table per module and the list of survivors."""
    lines = [
        "| module | mutants | killed | survived | timeout | killed % |",
        "|---|---|---|---|---|---|",
    ]
    survivors = []
    for key, outcomes in results.items():
        statuses = ("killed", "survived", "timeout")
        count = {s: sum(o.status == s for o in outcomes) for s in statuses}
        n = len(outcomes)
        rate = 100.0 * (count["killed"] + count["timeout"]) / n if n else float("nan")
        lines.append(
            f"| {key} | {n} | {count['killed']} | {count['survived']} | {count['timeout']} "
            f"| {rate:.0f} |"
        )
        survivors += [o for o in outcomes if o.status == "survived"]
    lines.append("")
    lines.append("Survivors:" if survivors else "No survivors.")
    for o in survivors:
        path = MODULES[o.mutant.module][0]
        lines.append(f"  {path}:{o.mutant.line}:{o.mutant.column}  {o.mutant.description}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modules", nargs="+", choices=sorted(MODULES), default=sorted(MODULES))
    parser.add_argument("--max-mutants", type=int, default=0, help="per module; 0 = all")
    parser.add_argument("--jobs", type=int, default=1, help="mutants run at once")
    parser.add_argument("--seed", type=int, default=0, help="of the --max-mutants sample")
    parser.add_argument("--repo", type=Path, default=Path(__file__).resolve().parents[1])
    parser.add_argument("--timeout-factor", type=float, default=4.0)
    parser.add_argument("--baseline-timeout", type=float, default=900.0)
    parser.add_argument("--json", type=Path, help="write all outcomes to this file")
    args = parser.parse_args(argv)
    repo = args.repo.resolve()
    results: dict[str, list[Outcome]] = {}
    with tempfile.TemporaryDirectory(prefix="tmeasy-mutation-") as tmp:
        copies = []
        for j in range(max(1, args.jobs)):
            copy = Path(tmp) / f"repo{j}"
            shutil.copytree(repo, copy, ignore=_IGNORE)
            copies.append(copy)
        for key in args.modules:
            results[key] = run_module(key, args, copies)
    print(report(results))
    if args.json:
        data = {k: [asdict(o) for o in v] for k, v in results.items()}
        args.json.write_text(json.dumps(data, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
