"""Structured NLP derivatives: the blocks' Jacobian and Hessian per block, mapped, scattered.

Why
---
With ``expand=True`` CasADi flattens the whole NLP into one SX graph and
differentiates it there: the Hessian of the Lagrangian of the braking NLP at
N = 800 is one instruction stream of 2.6 M instructions over a work vector
of 151 k doubles, far beyond the cache, and its cost per call grows faster
than N (12x from N = 100 to 800, the constraint Jacobian likewise).  Yet
the NLP is a chain of N copies of one small block (the Radau residuals of
one interval, :func:`ocp.core.transcription.radau_interval`) plus a few small
terms.  Here the block's Jacobian and the Hessian of lam_k' res_k are
differentiated once, as small SX Functions over the block's own ~20
variables, evaluated N times by ``map`` (each call's instructions and work
vector stay in L1), and their nonzeros are scattered into the NLP's global
sparsity by one constant sparse matrix, which sums where blocks share a
variable (the start state of interval k is the end state of interval k-1).
The remaining terms (objective, chain of the T_k, start conditions, path
inequalities) are small or linear: CasADi differentiates them as SX.

The block's arguments
---------------------
:class:`BlockNlp` holds the NLP as g = (vec(block.map(N)(*args)), rest).
Each argument of the block that depends on the decision vector w must be a
selection of w's entries mixed with entries that do not depend on w
(numbers, or expressions of the parameters P): :func:`selection` finds the
positions, and checks it.  Arguments free of w (the interval widths, P)
reach the mapped block as they are.  Any block Function works (algebraic
rows included); its first output is the residual.

Compiling a large block
-----------------------
A vehicle's interval Hessian is 150 k instructions in one C function: gcc
-O2 took 132 to 151 s and 2.5 GB for it, -O1 68 to 82 s and 2.1 GB
(register allocation grows faster than the function), -O0 16 to 20 s and
1 GB.  So the compiled derivatives are built as one library per Function,
the Hessian split by its nonzeros into pieces of at most
:data:`PIECE_INSTRUCTIONS` (each piece an SX Function of the same inputs;
the pieces repeat some shared subexpressions: 164 k instructions in two
pieces for the 150 k), and a source of :data:`LARGE_SOURCE_BYTES` or more is
compiled at the level ``$TMEASY_LARGE_KERNEL_LEVEL`` names, -O0 by default
(:func:`large_kernel_level`; ``$TMEASY_KERNEL_LEVEL`` sets the level of every
kernel, these included: :func:`tmeasy_sym.codegen.kernel_cache.kernel_level`).
Measured on the two-track stop from 20 m/s, one process from an empty
kernel cache: 32 s of wall time at -O0 against 144 s at -O2 (the solve
itself 10.1 s against 6.8 s: -O0 code is slower per call).  A user who
solves many stops on one machine sets ``TMEASY_LARGE_KERNEL_LEVEL=O2``
once: the -O2 libraries are entries of their own.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import itertools
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import casadi as ca
import numpy as np

from tmeasy_sym.cache import keyed_cache
from tmeasy_sym.codegen.compiler import compiles
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.codegen.kernel_cache import (
    LEVELS,
    KernelBuildError,
    entry_path,
    fallback_note,
    kernel_cache_dir,
    kernel_level,
    load_compiled,
    verified,
)
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.files import atomic_write

from .options import MAP_MODES

#: The block Functions by (block, its variable inputs, jit): an N sweep compiles once.
_BLOCKS = keyed_cache("ocp.core.structured._BLOCKS")

#: At most this many instructions per compiled piece of a block's Hessian.
PIECE_INSTRUCTIONS = 100_000
#: C sources of this size or more compile at :func:`large_kernel_level` [bytes].
LARGE_SOURCE_BYTES = 1_000_000
#: The block's residual with its reverse derivative is compiled where they have at most
#: this many instructions: the quarter car's 616 + 1,900; the two-track's 6,165 + 19,075
#: (600 kB of C; with its forward derivative too, 983 kB, it took 24 s at -O2 on a cold
#: cache, beside 20 s for its derivatives' pieces at -O0) stays in CasADi's VM.
RESIDUAL_INSTRUCTIONS = 10_000
#: Environment variable naming the optimization level of large sources.
LARGE_LEVEL_ENV = "TMEASY_LARGE_KERNEL_LEVEL"


def large_kernel_level() -> str:
    """The level of large sources: ``$TMEASY_LARGE_KERNEL_LEVEL`` (O0, O1, O2, O3), O0 unset."""
    level = os.environ.get(LARGE_LEVEL_ENV, "") or "O0"
    if level not in LEVELS:
        raise ParameterError(LARGE_LEVEL_ENV, level, f"must be one of {', '.join(LEVELS)}")
    return level


@dataclass(frozen=True, slots=True)
class BlockNlp:
    """An NLP ``min f(w, P) s.t. g = (vec(block.map(N)(*args)), rest)``.

    Attributes
    ----------
    w, p : casadi.MX
        Decision vector and parameter vector (symbols).
    f : casadi.MX
        Objective.
    block : casadi.Function
        One block (e.g. one collocation interval); its first output is its
        residual.
    args : tuple
        The arguments of ``block.map(nodes)``: MX expressions of w and p, or
        numbers; each has the block input's size or ``nodes`` times its
        columns.
    rest : casadi.MX
        The constraints after the blocks' residuals.
    nodes : int
        Number N of blocks.
    label : str
        The block in words, for the notes of its compile (e.g. "the two-track
        interval block").
    """

    w: ca.MX
    p: ca.MX
    f: ca.MX
    block: ca.Function
    args: tuple
    rest: ca.MX
    nodes: int
    label: str = "the OCP's interval block"

    def residuals(self, block: ca.Function | None = None) -> ca.MX:
        """The blocks' residuals vec(block.map(N)(*args)), through ``block`` where given
        (a Function of the block's signature, e.g. its compiled residual)."""
        return ca.vec((block or self.block).map(self.nodes)(*self.args))

    def nlp(self, block: ca.Function | None = None) -> dict:
        """``{x, p, f, g}`` for ``nlpsol`` (the residuals through ``block`` where given)."""
        g = ca.vertcat(self.residuals(block), self.rest)
        return {"x": self.w, "p": self.p, "f": self.f, "g": g}


@dataclass(frozen=True, slots=True)
class Layout:
    """Where the variables sit in the decision vector w of a structured Radau NLP.

    The layout of the NLPs the braking problems and the lane change build
    (the core's own transcription has :class:`ocp.core.transcription.Layout`).
    w = (tf_s, start, Z, U, T_1, ..., T_{N-1}): ``start`` the ``start`` free
    values of the start state (2 for the quarter car: sigma0_s, xe0_s),
    ``Z`` the scaled states at the d collocation points of each of the N
    intervals (ns x d*N, column-major), ``U`` the scaled controls
    (``controls`` x N, column-major) and T_k the stop time (in units of
    t_ref) as interval k sees it, T_0 = tf_s; the NLP chains them by
    T_{k+1} = T_k (no dense column of one tf in the Jacobian).
    """

    nodes: int
    degree: int
    states: int
    start: int = 2
    controls: int = 1

    @property
    def size(self) -> int:
        """Number of decision variables."""
        nz = self.states * self.degree * self.nodes
        return 1 + self.start + nz + (self.controls + 1) * self.nodes - 1

    def state_index(self, state: int, column: int) -> int:
        """Position in w of ``state`` at collocation column ``column`` (0 ... d*N - 1)."""
        return 1 + self.start + column * self.states + state

    def split(self, w):
        """(tf_s, start, Z as ns x (d*N), U as controls x N) of a vector ``w``."""
        nz, head = self.states * self.degree * self.nodes, 1 + self.start
        Z = ca.reshape(w[head : head + nz], self.states, self.degree * self.nodes)
        nu = self.controls * self.nodes
        U = ca.reshape(w[head + nz : head + nz + nu], self.controls, self.nodes)
        return w[0], w[1:head], Z, U

    def interval_times(self, w):
        """(T_0, ..., T_{N-1}) of a vector ``w`` as a 1 x N row."""
        tail = w[self.size - self.nodes + 1 :]
        return ca.horzcat(w[0], ca.reshape(tail, 1, self.nodes - 1))

    def join(self, tf_s, start, Z, U) -> np.ndarray:
        """Inverse of :meth:`split` and :meth:`interval_times` for numbers.

        ``tf_s`` is one stop time (every T_k equal) or the N values T_k.
        """
        T = np.broadcast_to(np.ravel(np.asarray(tf_s, dtype=float)), (self.nodes,))
        parts = [T[:1], np.ravel(start), np.ravel(Z, order="F"), np.ravel(U, order="F"), T[1:]]
        return np.concatenate(parts)


def selection(expr: ca.MX, w: ca.MX) -> tuple[np.ndarray, ca.MX]:
    """Where the entries of vec(expr) sit in ``w``: ``(index, offset)``.

    ``index[i]`` is the position in w of entry i, or -1 where the entry does
    not depend on w; then it is ``offset[i]`` (an expression free of w).

    Raises
    ------
    ValueError
        If an entry depends on w other than as one of its entries.
    """
    v = ca.vec(expr)
    jac = ca.jacobian(v, w)
    if ca.symvar(jac):
        raise ValueError("argument: not a selection of w (its derivative is not constant)")
    J = ca.evalf(jac)
    rows, cols = (np.asarray(a, dtype=int) for a in J.sparsity().get_triplet())
    values = np.asarray(J.nonzeros(), dtype=float)
    keep = values != 0.0
    rows, cols, values = rows[keep], cols[keep], values[keep]
    if np.any(values != 1.0) or np.unique(rows).size != rows.size:
        raise ValueError("argument: an entry is not a single entry of w")
    index = np.full(v.numel(), -1, dtype=int)
    index[rows] = cols
    offset = ca.substitute(v, w, ca.MX.zeros(w.sparsity()))
    if rows.size:
        picked = offset[rows.tolist()]  # zero, whatever the other symbols (P) are
        symbols, rng = ca.symvar(picked), np.random.default_rng(0)
        value = ca.Function("picked", symbols, [picked]).call(
            [rng.normal(size=s.shape) for s in symbols]
        )[0]
        if np.any(np.asarray(value) != 0.0):
            raise ValueError("argument: an entry of w is shifted by a term")
    return index, offset


def gather(parts: BlockNlp) -> tuple[list[int], np.ndarray, ca.MX, list]:
    """The blocks' variables as positions in wext = (w, offsets).

    Returns ``(variables, index, wext, others)``: the block inputs that
    depend on w, the (nx x N) positions in wext of each block's local
    variable vector x_k = (vec of those inputs' slices), wext, and the
    other arguments (as given).
    """
    n_w, N, block = parts.w.numel(), parts.nodes, parts.block
    pieces, extra, others, variables = [], [], [], []
    size = n_w
    for j, arg in enumerate(parts.args):
        if not (isinstance(arg, ca.MX) and ca.depends_on(arg, parts.w)):
            others.append(arg)
            continue
        variables.append(j)
        rows, cols = block.size1_in(j), block.size2_in(j)
        if arg.size1() != rows or arg.size2() not in (cols, cols * N):
            raise ValueError(f"argument {block.name_in(j)}: shape {arg.shape} does not fit")
        index, offset = selection(arg, parts.w)
        free = np.flatnonzero(index < 0)
        if free.size:
            extra.append(offset[free.tolist()])
            index[free] = size + np.arange(free.size)
            size += free.size
        index = index.reshape((rows, arg.size2()), order="F")
        if arg.size2() == cols:  # the same variables for every block
            index = np.tile(index, (1, N))
        pieces.append(np.stack([index[:, k * cols : (k + 1) * cols].ravel(order="F")
                                for k in range(N)], axis=1))  # fmt: skip
    wext = ca.vertcat(parts.w, *extra)
    return variables, np.vstack(pieces), wext, others


class BlockFunctions(NamedTuple):
    """What :func:`block_functions` gives: ``jac``, ``hess``, their local sparsities and
    ``residual``, the block itself (compiled, with its reverse derivative, where ``jit``
    compiles and it is small enough; else the block as given)."""

    jac: ca.Function
    hess: ca.Function
    jac_sparsity: ca.Sparsity
    hess_sparsity: ca.Sparsity
    residual: ca.Function


def block_functions(
    block: ca.Function,
    variables: list[int],
    jit: bool | str = False,
    label: str = "the OCP's interval block",
) -> BlockFunctions:
    """The block's ``(jac, hess)`` over its local variables x, as small SX Functions.

    ``jac: (x, others...) -> (res, nonzeros of d res/dx)``;
    ``hess: (x, others..., lam) -> nonzeros of triu(d^2 (lam' res)/dx^2)``;
    also returned: the two local sparsities and the block's residual Function
    (:class:`BlockFunctions`).  Compiled, the residual's library also holds its
    reverse derivative (``adj1_`` + its name, which ``casadi.external`` finds),
    so the NLP's constraints can go through it and still give nlpsol the
    multipliers of the parameters (lam_p); other derivatives are not there, nor
    needed, since ``jac`` and ``hess`` give nlpsol the NLP's.  A residual of
    more than :data:`RESIDUAL_INSTRUCTIONS` stays the block as given.  Cached by the block's
    serialization (:data:`_BLOCKS`), so that solvers for several N share one
    compilation.  ``label`` names the block in the notes of its compile.
    """
    jit = compiles(jit)
    digest = hashlib.sha256(block.serialize().encode()).hexdigest()
    key = (digest, tuple(variables), jit)
    return _BLOCKS.get(key, lambda: _stored_or_built(block, variables, jit, label, digest))


def _stored_or_built(block, variables, jit: bool, label: str, digest: str):
    """The compiled block Functions from their manifest in the kernel cache
    (:func:`manifest_path`), else built by :func:`_block_functions` (which
    writes the manifest)."""
    if jit:
        stored = _from_manifest(manifest_path(digest, variables), block)
        if stored is not None:
            return stored
    return _block_functions(block, variables, jit, label, digest)


def _block_functions(block: ca.Function, variables: list[int], jit: bool, label: str, digest: str):
    syms = [ca.SX.sym(block.name_in(j), block.sparsity_in(j)) for j in range(block.n_in())]
    x = ca.vertcat(*[ca.vec(syms[j]) for j in variables])
    others = [s for j, s in enumerate(syms) if j not in variables]
    res = ca.vec(block.call(syms)[0])
    J = ca.jacobian(res, x)
    lam = ca.SX.sym("lam", res.numel())
    H = ca.triu(ca.hessian(ca.dot(lam, res), x)[0])
    names = ["x", *[block.name_in(j) for j in range(block.n_in()) if j not in variables]]
    cse = {"cse": True}  # the block's derivatives repeat subexpressions; CasADi merges them
    jac = ca.Function(f"{block.name()}_jac", [x, *others], [res, _nonzeros(J)],
                      names, ["res", "jac"], cse)  # fmt: skip
    hess = ca.Function(f"{block.name()}_hess", [x, *others, lam], [_nonzeros(H)],
                       [*names, "lam"], ["hess"], cse)  # fmt: skip
    residual = block
    if jit:
        try:
            jac, hess, residual, entries = _compiled(
                jac, hess, _residual(block), f"the derivatives of {label}"
            )
        except KernelBuildError as err:  # a failed build, an unwritable cache folder
            fallback_note(err, "the OCP's interval derivatives run uncompiled (CasADi's VM)")
            residual = block
        else:
            _write_manifest(manifest_path(digest, variables), entries, hess,
                            J.sparsity(), H.sparsity())  # fmt: skip
    return BlockFunctions(jac, hess, J.sparsity(), H.sparsity(), residual)


def _residual(block: ca.Function) -> ca.Function:
    """The block as an SX Function of its own name and signature."""
    return block.expand() if block.is_a("MXFunction") else block


# The manifest of a block's compiled derivatives
# ----------------------------------------------
# Building the derivatives of a vehicle's interval block is symbolic work of
# its own before any compile: the Hessian, CasADi's common-subexpression
# elimination, the pieces and their C sources took about 4.5 s on a quiet
# machine for the two-track stop and the lane change, in every process, also
# when the libraries are in the cache.  The manifest (a small JSON file
# beside the libraries) records which libraries a block's derivatives are
# and the two local sparsities, so a later process loads them without
# building anything.  It is named by everything the libraries depend on: the
# block's serialization, its variable inputs, the pieces' size, the levels,
# the compiler, CasADi's version and the source of the functions that derive
# them (a change of that code names other manifests).  A manifest that does
# not parse, names a library that is missing or fails its digest, or does
# not load, is ignored: the derivatives are built again and the manifest
# written again.

#: The manifest's format (its ``format`` entry).
MANIFEST_FORMAT = 2


def manifest_path(digest: str, variables) -> Path:
    """The manifest of the compiled derivatives of the block of serialization
    digest ``digest`` over its inputs ``variables`` (in the kernel cache)."""
    parts = [digest, repr(tuple(variables)), str(PIECE_INSTRUCTIONS), str(LARGE_SOURCE_BYTES),
             large_kernel_level(), kernel_level(""), find_compiler() or "", ca.__version__,
             _derivation(), str(MANIFEST_FORMAT)]  # fmt: skip
    key = hashlib.sha256("\0".join(parts).encode()).hexdigest()
    return kernel_cache_dir() / f"ocp-block-manifest-{key[:24]}.json"


def _write_manifest(path: Path, entries: dict, hess: ca.Function, J_sp, H_sp) -> None:
    """Record ``entries`` ({"res", "jac", "hess"}: [library, Function name] of the
    residual or None, of the Jacobian, and a list of the Hessian's pieces) and the
    sparsities; a cache that cannot be written only costs the next process the build."""
    data = {
        "format": MANIFEST_FORMAT,
        **entries,
        "hess_name": hess.name(),
        "hess_out": hess.name_out(0),
        "jac_sparsity": J_sp.serialize(),
        "hess_sparsity": H_sp.serialize(),
    }
    try:
        with atomic_write(path, immediate=True) as out:
            json.dump(data, out)
    except OSError:
        pass


def _from_manifest(path: Path, block: ca.Function) -> BlockFunctions | None:
    """The block's Functions from the manifest ``path`` (``block`` the residual where the
    manifest names none), or None."""
    try:
        data = json.loads(path.read_text())
        if data.get("format") != MANIFEST_FORMAT:
            return None
        folder = path.parent
        loaded = []
        named = [data["jac"], *data["hess"], *([data["res"]] if data["res"] else [])]
        for library, name in named:
            entry = folder / library
            if Path(library).name != library or not verified(entry):
                return None
            loaded.append(ca.external(name, str(entry)))
        J_sp = ca.Sparsity.deserialize(data["jac_sparsity"])
        H_sp = ca.Sparsity.deserialize(data["hess_sparsity"])
        jac, parts = loaded[0], loaded[1 : 1 + len(data["hess"])]
        residual = loaded[-1] if data["res"] else block
        hess = _joined(parts, data["hess_name"], data["hess_out"])
    except (OSError, ValueError, KeyError, TypeError, RuntimeError):
        return None
    return BlockFunctions(jac, hess, J_sp, H_sp, residual)


def _joined(parts: list[ca.Function], name: str, out: str) -> ca.Function:
    """The Hessian pieces ``parts`` (same inputs) as one Function ``name``."""
    if len(parts) == 1:
        return parts[0]
    args = parts[0].mx_in()
    joined = ca.vertcat(*[piece(*args) for piece in parts])
    return ca.Function(name, args, [joined], parts[0].name_in(), [out])


def _compiled(jac: ca.Function, hess: ca.Function, residual: ca.Function, what: str):
    """``jac``, ``hess`` and ``residual`` (with its reverse derivative in its library) as
    C, compiled once per source into the kernel cache
    (:func:`tmeasy_sym.codegen.kernel_cache.load_compiled`: verified before it is
    loaded, rebuilt once when it is damaged) and loaded with ``casadi.external``:
    a later process finds the libraries there.

    One library per Function and per piece of the Hessian (:func:`pieces`);
    the pieces are joined again by an MX Function of ``hess``'s name and
    signature.  Sources of :data:`LARGE_SOURCE_BYTES` or more compile at
    :func:`large_kernel_level` (module docstring), the others at -O2.

    The residual is compiled with its reverse derivative (lam_p's) where they
    have at most :data:`RESIDUAL_INSTRUCTIONS`; a larger one stays the SX
    Function it is.

    Also returned: the libraries' entries for the manifest, ``{"res": [file
    name, Function name] or None, "jac": [...], "hess": [[...], ...]}``.
    """
    level = large_kernel_level()
    parts = pieces(hess, PIECE_INSTRUCTIONS)
    res_entries, reverse = [None], residual.reverse(1)
    if residual.n_instructions() + reverse.n_instructions() <= RESIDUAL_INSTRUCTIONS:
        (residual,), res_entries = _libraries([residual], f"{what}: residual", level, [[reverse]])
    (jac,), jac_entries = _libraries([jac], f"{what}: Jacobian", level)
    loaded, hess_entries = _libraries(parts, f"{what}: Hessian", level)
    hess = _joined(loaded, hess.name(), hess.name_out(0))
    entries = {"res": res_entries[0], "jac": jac_entries[0], "hess": hess_entries}
    return jac, hess, residual, entries


def _libraries(functions: list[ca.Function], what: str, level: str, more=None):
    """Each Function compiled into a library of its own (numbered in the notes), with
    the Functions of ``more[k]`` beside the k-th, and the libraries' entries
    ``[[file name, Function name], ...]``."""
    out, entries = [], []
    compiler = find_compiler()
    for k, F in enumerate(functions):
        gen = ca.CodeGenerator(f"{F.name()}.c")
        gen.add(F)
        for G in more[k] if more else ():
            gen.add(G)
        source = gen.dump()
        label = what if len(functions) == 1 else f"{what}, part {k + 1} of {len(functions)}"
        # (load_compiled and entry_path put $TMEASY_KERNEL_LEVEL in place of it)
        lib_level = level if len(source) >= LARGE_SOURCE_BYTES else "O2"
        loader = _external(F.name())
        out.append(load_compiled("ocp-block", source, loader, compiler, what=label,
                                 level=lib_level))  # fmt: skip
        if compiler is not None:
            entries.append([entry_path("ocp-block", source, compiler, lib_level).name, F.name()])
    return out, entries


def _external(name: str):
    """The loader of the Function ``name`` from a library path."""
    return lambda path: ca.external(name, str(path))


def pieces(F: ca.Function, most: int) -> list[ca.Function]:
    """``F`` (an SX Function with one column output) split by its output's
    nonzeros into SX Functions of about ``most`` instructions or fewer.

    The pieces take ``F``'s inputs; their outputs stacked are ``F``'s.  A
    Function within ``most`` is returned alone.
    """
    count = max(1, math.ceil(F.n_instructions() / most))
    if count == 1:
        return [F]
    args = F.sx_in()
    (out,) = F.call(args)
    n = out.numel()
    bounds = np.linspace(0, n, count + 1).round().astype(int)
    return [
        ca.Function(
            f"{F.name()}_{k}",
            args,
            [out[int(a) : int(b)]],
            F.name_in(),
            [f"{F.name_out(0)}_{k}"],
            {"cse": True},
        )
        for k, (a, b) in enumerate(itertools.pairwise(bounds))
    ]


def _nonzeros(M: ca.SX) -> ca.SX:
    return ca.vertcat(*M.nonzeros()) if M.nnz() else ca.SX(0, 1)


def scatter(shape, rows, cols, sources, weights, n_sources: int):
    """Global sparsity of the triplets (rows, cols) and the matrix A: nonzeros = A @ sources.

    Triplets that meet in one entry are summed, each with its weight.
    """
    nrow, ncol = shape
    key = np.asarray(cols, dtype=np.int64) * nrow + np.asarray(rows, dtype=np.int64)
    unique, position = np.unique(key, return_inverse=True)
    sp = ca.Sparsity.triplet(nrow, ncol, (unique % nrow).tolist(), (unique // nrow).tolist())
    n = unique.size  # pairs (nonzero, source) in column-major order, the order of A's nonzeros
    pair = np.asarray(sources, dtype=np.int64) * n + position.astype(np.int64)
    pairs, where = np.unique(pair, return_inverse=True)
    summed = np.bincount(where, weights=np.asarray(weights, dtype=float))
    A_sp = ca.Sparsity.triplet(n, n_sources, (pairs % n).tolist(), (pairs // n).tolist())
    return sp, ca.DM(A_sp, summed)


def structured_nlp(parts: BlockNlp, *, map_mode: str = "serial", jit: bool | str = False):
    """``({"jac_g": ..., "hess_lag": ...}, residual)``: nlpsol's options from ``parts``,
    and the block's residual Function (compiled where ``jit`` compiles:
    :func:`block_functions`) for the NLP's constraints, ``parts.nlp(residual)``.

    ``jac_g: (x, p) -> (g, jac_g_x)`` and ``hess_lag: (x, p, lam_f, lam_g)
    -> triu_hess_gamma_x_x`` (the upper triangle), the signatures nlpsol's
    own ``nlp_jac_g`` and ``nlp_hess_l`` have.  ``map_mode``: how the block
    Functions run over the N blocks; ``jit``: compile the two block Functions
    (CasADi's "shell" compiler, -O2).
    """
    if map_mode not in MAP_MODES:
        raise ValueError(f"map_mode {map_mode!r}: must be one of {', '.join(MAP_MODES)}")
    variables, index, wext, others = gather(parts)
    jac, hess, J_sp, H_sp, residual = block_functions(parts.block, variables, jit, parts.label)
    w, P, N = parts.w, parts.p, parts.nodes
    X = wext[ca.DM(index)]
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", parts.residuals().numel()
                                                  + parts.rest.numel())  # fmt: skip
    nr = jac.size1_out(0)
    rest_jac, rest_hess, rJ_sp, rH_sp = _rest_functions(parts)
    res, jac_vals = jac.map(N, map_mode)(X, *others)
    rest, rest_jnz = rest_jac(w, P)
    n_g, n_w = N * nr + parts.rest.numel(), w.numel()
    sp, A = scatter((n_g, n_w), *_jacobian_triplets(J_sp, rJ_sp, index, n_w, N, nr))
    J = ca.MX(sp, ca.mtimes(A, ca.vertcat(ca.vec(jac_vals), rest_jnz)))
    jac_g = ca.Function("nlp_jac_g", [w, P], [ca.vertcat(ca.vec(res), rest), J],
                        ["x", "p"], ["g", "jac_g_x"])  # fmt: skip
    Lam = ca.reshape(lam_g[: N * nr], nr, N)
    hess_vals = hess.map(N, map_mode)(X, *others, Lam)
    rest_hnz = rest_hess(w, P, lam_f, lam_g[N * nr :])
    sp, A = scatter((n_w, n_w), *_hessian_triplets(H_sp, rH_sp, index, n_w, N))
    H = ca.MX(sp, ca.mtimes(A, ca.vertcat(ca.vec(hess_vals), rest_hnz)))
    hess_lag = ca.Function("nlp_hess_l", [w, P, lam_f, lam_g], [H],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])  # fmt: skip
    return {"jac_g": jac_g, "hess_lag": hess_lag}, residual


def _rest_functions(parts: BlockNlp):
    """SX derivatives of the objective and the rest: (jac, hess) and their sparsities."""
    expanded = ca.Function("rest", [parts.w, parts.p], [parts.f, parts.rest]).expand()
    w = ca.SX.sym("w", parts.w.sparsity())
    P = ca.SX.sym("p", parts.p.sparsity())
    f, rest = expanded(w, P)
    lam_f, lam_r = ca.SX.sym("lam_f"), ca.SX.sym("lam_r", rest.numel())
    J = ca.jacobian(rest, w)
    H = ca.triu(ca.hessian(lam_f * f + ca.dot(lam_r, rest), w)[0])
    jac = ca.Function("rest_jac", [w, P], [rest, _nonzeros(J)])
    hess = ca.Function("rest_hess", [w, P, lam_f, lam_r], [_nonzeros(H)])
    return jac, hess, J.sparsity(), H.sparsity()


def _jacobian_triplets(local: ca.Sparsity, rest: ca.Sparsity, index, n_w: int, N: int, nr: int):
    r, c = (np.asarray(a, dtype=np.int64) for a in local.get_triplet())
    nnz = r.size
    k = np.repeat(np.arange(N), nnz)
    rows = np.tile(r, N) + k * nr
    cols = index[np.tile(c, N), k]
    sources = np.arange(N * nnz)
    keep = cols < n_w
    rr, rc = (np.asarray(a, dtype=np.int64) for a in rest.get_triplet())
    rows = np.concatenate([rows[keep], rr + N * nr])
    cols = np.concatenate([cols[keep], rc])
    sources = np.concatenate([sources[keep], N * nnz + np.arange(rr.size)])
    return rows, cols, sources, np.ones(rows.size), N * nnz + rr.size


def _hessian_triplets(local: ca.Sparsity, rest: ca.Sparsity, index, n_w: int, N: int):
    i, j = (np.asarray(a, dtype=np.int64) for a in local.get_triplet())
    nnz = i.size
    k = np.repeat(np.arange(N), nnz)
    gi, gj = index[np.tile(i, N), k], index[np.tile(j, N), k]
    # an off-diagonal local entry whose two variables are one global variable counts twice
    weights = np.where((np.tile(i, N) != np.tile(j, N)) & (gi == gj), 2.0, 1.0)
    keep = (gi < n_w) & (gj < n_w)
    sources = np.arange(N * nnz)[keep]
    rows, cols = np.minimum(gi, gj)[keep], np.maximum(gi, gj)[keep]
    rr, rc = (np.asarray(a, dtype=np.int64) for a in rest.get_triplet())
    rows, cols = np.concatenate([rows, rr]), np.concatenate([cols, rc])
    sources = np.concatenate([sources, N * nnz + np.arange(rr.size)])
    weights = np.concatenate([weights[keep], np.ones(rr.size)])
    return rows, cols, sources, weights, N * nnz + rr.size


@functools.cache
def _derivation() -> str:
    """Digest of the source of the code that derives and compiles a block's derivatives,
    part of a manifest's name (read on the first manifest, not when the module loads)."""
    functions = (_block_functions, _compiled, _libraries, pieces, _nonzeros)
    return hashlib.sha256("".join(inspect.getsource(f) for f in functions).encode()).hexdigest()
