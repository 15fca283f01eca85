"""The two-track vehicle's fixed steps with its four tires in SIMD lanes.

The step of :mod:`.vehicle` is one SX Function: CasADi writes its four
tires one after the other, in scalar code (364 ns for the explicit Euler
step, prepared, issue 29; Heun twice that).  The four tires compute the
same expressions on different inputs, so here the right-hand side is split
into three SX Functions (:func:`vehicle_parts`), each emitted as
straight-line C by :func:`~tmeasy_sym.codegen.soa_emit.straight_lines`:

- ``pre(x, u, road, p_vehicle) -> (w, g)``: gravity in the body frame, the
  wheel loads, the contact velocities in the wheel frames; ``w`` holds the
  11 inputs of :data:`WHEEL_INPUTS` of the four wheels (entry
  ``c*4 + wheel``), ``g`` = (gx, gy);
- ``wheel(w_i, p_tire, p_vehicle) -> o_i``: one wheel's tire
  (:func:`~tmeasy_sym.model.vehicle.wheel_tire`) and its brake torque,
  :data:`WHEEL_OUTPUTS`, run as a loop over the four wheels that the
  compiler vectorizes (AVX2: four doubles, one tire per lane);
- ``post(x, u, g, o, p_vehicle) -> ode``: the equations of motion
  (:func:`~tmeasy_sym.model.vehicle.assemble`) and the load filter.

Each part is split by :func:`~tmeasy_sym.codegen.hoist.hoist` first: what
the road, tire and vehicle values and h alone give is computed once, in the
vector ``q`` (:meth:`VehicleLanes.prepare`).  The wheel's divisions are
deferred (``straight_lines(..., fractions=FRACTIONS)``): values are kept as
numerator and denominator through sums, products and quotients and divided
out only where a comparison, a square root or an output needs them, at the
fewest places (a minimum cut): the hmmwv tire divides 14 times instead of
22, the paper tire 4 instead of 9; its multiplications by powers of two
(``0.5 * (2 * x)``) are carried as exact scales and multiplied out only
where a value is needed (:func:`~.soa_emit.scaled_lines`: the same values
bit for bit, 27 multiplications fewer per tire), and the two pairs of
quotients a / b and b / a it makes take one division each
(:func:`~.soa_emit.paired_quotients`: 12 divisions).  The cosines and sines of the yaw and
steering angles are the kernel's own (``lanes_sincos``: Cody and Waite's
reduction, fdlibm's polynomials, within 2.3e-16 of libm's; libm's beyond
1e5 rad), a loop that vectorizes over vehicles.  The schemes
(:data:`LANE_SCHEMES`) are explicit Euler and Heun, written as
:mod:`.fixed_step` writes them (``x + h*k1``, ``x + h/2*(k1 + k2)``), and
the linearly implicit trapezoidal rule x + h*W^-1 f(x), W = I - h/2*J(x),
J = d f/d x, in four more parts (:func:`implicit_parts`):

- ``wheel_jac``: the tire with its Jacobian w.r.t. the eight wheel inputs
  that the state gives (:data:`WHEEL_STATE_INPUTS`; 42 nonzeros for the
  hmmwv tire), the four tires in lanes as ``wheel`` (no division deferred:
  the Jacobian's products of fractions cost more than they save);
- ``mid`` (scalar): f, the rest's Jacobian with the tires' outputs held,
  and in lanes each wheel's chain-rule factors: d w_i/d x of the rest and
  d f/d o_i of its block's rows and of the rest's;
- ``elim`` (the four wheels in lanes): each wheel's 4 x 4 block of W
  inverted, and its part of the Schur complement of the rest and of its
  right-hand side;
- ``final`` (scalar): the 8 x 8 Schur complement (X, Y, psi, vx, vy, r and
  the filter states) solved by :func:`~.fixed_step.block_solver` (its 6 x 6
  block by Gaussian elimination without pivoting, where
  :func:`~.fixed_step.schur_solver` takes QR: the part in 90 ns instead of 250), the
  wheels' states by back substitution, x + h*k.

J is never formed: the chain rule runs through the nonzeros of the tires'
Jacobians and of the factors, and the elimination of W by its wheel blocks
is :func:`~.fixed_step.schur_solver`'s, rearranged so that each wheel's part
is its lane's.  The results are those of
:func:`~tmeasy_sym.codegen.vehicle.vehicle_step_function` to rounding
(``solver="blocks"`` for the implicit step; ``tests/unit/test_vehicle_lanes.py``:
within 1e-12 of each state's scale; about 4e-16 at the states it steps at
1 ms, 1e-13 at a stiff 50 ms step).  The implicit step costs about five
explicit Euler steps (about 760 ns where Euler takes 147 ns, the
benchmark's point): the tires with their Jacobians about 400 ns, the
wheels' elimination 90 ns, the scalar Schur solve 90 ns, ``mid`` 40 ns, the
rest (``pre``, the sines and cosines, the calls) about 100 ns.

The same C holds the batch call ``tmeasy_lanes_batch``: N vehicles, each
its own state, controls and (optionally) q, stepped k times with the
controls held; the arrays are structures of arrays (state j of vehicle i at
``j*N + i``).  The implicit step is a kernel of its own (``vehicle_lanes(...,
implicit=True)``: the explicit kernel's users neither build nor load its
160 kB of C) and goes one vehicle at a time.  For the
explicit steps, with one q for all, the vehicles go in blocks of
:data:`BLOCK` = 4, each block's states gathered into local structures of
arrays for its k steps: ``pre`` and ``post`` are loops over the block's
vehicles (one vehicle per lane) and the tires a loop over its 16 tire
lanes, two vectors per iteration (two chains side by side, which the
scheduler interleaves); with a q per vehicle, one vehicle at a time.  The
OpenMP threads take the blocks on a dynamic schedule (a thread on a core
that other work shares takes fewer); each vehicle's steps are the same
whichever thread takes them, and bit for bit the single steps (the same
operations in every lane).

Compiled at ``-O3`` into the kernel cache
(:func:`~tmeasy_sym.codegen.kernel_cache.load_compiled`), each function in
a vector and a baseline clone (``target_clones``: ``arch=x86-64-v3``, AVX2
with FMA, under GCC 12 and later, else ``avx2``).  Under GCC the source
turns on the first instruction scheduling pass (``schedule-insns`` with
``sched-pressure``, a ``#pragma GCC optimize``), which x86 builds leave
off: the tire is one long block of straight-line code whose divisions and
square roots wait on each other, and scheduled before the registers are
allocated its independent chains interleave (the explicit Euler step about
25 % faster; the values are the same, only the order of independent
instructions changes).
"""

from __future__ import annotations

import ctypes
import subprocess
from dataclasses import dataclass, field
from itertools import accumulate
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import ParameterError, SimulationError, TMeasyError
from ..files import atomic_folder
from ..laws.vehicle_loads import LEFT, WHEELS, gravity_in_body, wheel_loads, wheel_positions
from ..model.functions import tire_vector
from ..model.vehicle import CONTROLS, assemble, close, split_state, state_size, wheel_tire
from ..model.wheel import brake_torque
from ..params.layout import ParameterValues, TireStructure, TireValues, tire_layout
from ..params.parameters import TireParameters
from ..params.vehicles import TwoTrackParameters, vehicle_layout, vehicle_vector
from . import compiler as compilers
from .fixed_step import GAMMA, block_solver
from .hoist import Hoisted, hoist
from .kernel_cache import OPENMP_FLAG, load_compiled
from .soa_emit import paired_quotients, scaled_lines, straight_lines
from .vehicle import WHEEL_BLOCKS

__all__ = [
    "LANE_SCHEMES",
    "WHEEL_INPUTS",
    "WHEEL_OUTPUTS",
    "WHEEL_STATE_INPUTS",
    "VehicleLanes",
    "implicit_parts",
    "lanes_bench",
    "lanes_source",
    "vehicle_lanes",
    "vehicle_parts",
]

#: The schemes of the lane kernel: explicit Euler, Heun and the linearly implicit
#: trapezoidal rule (:mod:`.fixed_step`'s, W solved by the wheel blocks).
LANE_SCHEMES = ("explicit_euler", "heun", "linear_trapezoidal")
#: Inputs of one wheel (``pre``'s output ``w``, entry ``c*4 + wheel``).
WHEEL_INPUTS = ("vxw", "vyw", "Omega", "Fz", "xe", "ye", "psie", "r", "factor", "TD", "TBmax")
#: Outputs of one wheel (``wheel``'s output, entry ``c*4 + wheel`` in ``post``'s input ``o``).
WHEEL_OUTPUTS = ("Fx", "Fy", "Mz", "Mb", "TB", "dxe", "dye", "dpsie")
#: The wheel's inputs that the state gives (the rest, the road's friction factor and
#: the controls, are held over a step): the tire's Jacobian is taken w.r.t. these.
WHEEL_STATE_INPUTS = WHEEL_INPUTS[:8]
NX = state_size("filtered")
NU = len(CONTROLS)
#: Optimization level of the kernel (``kernel_cache.LEVELS``).
LEVEL = "O3"
#: The tire's divisions deferred (``soa_emit.straight_lines``: at most this many
#: factors in a denominator): the hmmwv tire's 22 divisions become 14.
FRACTIONS = 8


def vehicle_parts(tire: TireParameters | TireStructure) -> tuple[ca.Function, ...]:
    """``(pre, wheel, post)``: the filtered vehicle's right-hand side in three SX Functions.

    ``post(x, u, g, o, p_vehicle)`` of ``wheel`` over the four columns of
    ``pre(x, u, road, p_vehicle)`` is the ``ode`` of
    :func:`~tmeasy_sym.codegen.vehicle.vehicle_ode_function` (module docstring).
    """
    structure = TireStructure.of(tire)
    x, u = ca.SX.sym("x", NX), ca.SX.sym("u", NU)
    road = ca.SX.sym("road", 4)
    p_tire = ca.SX.sym("p_tire", tire_layout(structure).size)
    p_vehicle = ca.SX.sym("p_vehicle", vehicle_layout().size)
    tv = TireValues.from_vector(structure, p_tire)
    vp = ParameterValues.from_vector(vehicle_layout(), p_vehicle)
    s = split_state(x)
    # pre: as model.vehicle.tire_forces computes the wheels' inputs
    gx, gy, gN = gravity_in_body(vp["g"], road[0], road[1], s["psi"])
    Fz = wheel_loads(vp, s["ax_f"], s["ay_f"], gx, gy, gN)
    steer = (u[0], u[0], 0.0, 0.0)
    columns = []
    for i, (w, (xi, yi)) in enumerate(zip(WHEELS, wheel_positions(vp), strict=True)):
        vcx, vcy = s["vx"] - s["r"] * yi, s["vy"] + s["r"] * xi
        c, sn = ca.cos(steer[i]), ca.sin(steer[i])
        factor = road[2] if LEFT[i] else road[3]
        columns.append([
            c * vcx + sn * vcy, -sn * vcx + c * vcy, s[f"Omega_{w}"], Fz[i], s[f"xe_{w}"],
            s[f"ye_{w}"], s[f"psie_{w}"], s["r"], factor, u[1 + i], u[5 + i],
        ])  # fmt: skip
    wheel_in = ca.vertcat(*(columns[i][c] for c in range(len(WHEEL_INPUTS)) for i in range(4)))
    pre = ca.Function(
        "tmeasy_lanes_pre", [x, u, road, p_vehicle], [wheel_in, ca.vertcat(gx, gy)],
        ["x", "u", "road", "p_vehicle"], ["w", "g"], {"cse": True},
    )  # fmt: skip
    # wheel: one tire and its brake
    wi = ca.SX.sym("w", len(WHEEL_INPUTS))
    a = dict(zip(WHEEL_INPUTS, ca.vertsplit(wi), strict=True))
    tire_out = wheel_tire(
        tv, vp, a["vxw"], a["vyw"], a["Omega"], a["Fz"], a["xe"], a["ye"], a["psie"], a["r"],
        a["factor"],
    )  # fmt: skip
    TB = brake_torque(a["TD"], a["TBmax"], tire_out["Fx"], a["Omega"], vp["rS"], vp["dN"])
    values = {**tire_out, "TB": TB}
    wheel = ca.Function(
        "tmeasy_lanes_wheel", [wi, p_tire, p_vehicle],
        [ca.vertcat(*(values[n] for n in WHEEL_OUTPUTS))],
        ["w", "p_tire", "p_vehicle"], ["o"], {"cse": True},
    )  # fmt: skip
    # post: the equations of motion from the wheels' outputs
    g = ca.SX.sym("g", 2)
    o = ca.SX.sym("o", 4 * len(WHEEL_OUTPUTS))
    col = {n: [o[c * 4 + i] for i in range(4)] for c, n in enumerate(WHEEL_OUTPUTS)}
    tires = [{n: col[n][i] for n in WHEEL_OUTPUTS} for i in range(4)]
    forces = {"gravity": (g[0], g[1], None), "delta": steer, "tires": tires}
    motion = assemble(vp, x, forces, [u[1 + i] for i in range(4)], col["TB"])
    ode = close(vp, x, ca.SX(0, 1), motion, "filtered")[0]
    post = ca.Function(
        "tmeasy_lanes_post", [x, u, g, o, p_vehicle], [ode],
        ["x", "u", "g", "o", "p_vehicle"], ["ode"], {"cse": True},
    )  # fmt: skip
    return pre, wheel, post


#: The states that are not a wheel's (X, Y, psi, vx, vy, r and the filter states):
#: the Schur complement of the wheel blocks of W is theirs.
REST = tuple(j for j in range(NX) if all(j not in block for block in WHEEL_BLOCKS))


def _union(matrices: list[ca.SX]) -> ca.Sparsity:
    sparsity = matrices[0].sparsity()
    for m in matrices[1:]:
        sparsity = sparsity + m.sparsity()
    return sparsity


def _spread(matrices: list[ca.SX], sparsity: ca.Sparsity) -> ca.SX:
    """The four wheels' matrices on one pattern, their nonzeros in lanes (entry k*4 + wheel)."""
    nz = [ca.project(m, sparsity).nz[:] for m in matrices]
    return ca.vertcat(*(nz[i][k] for k in range(sparsity.nnz()) for i in range(4)))


def _lane(v: ca.SX, sparsity: ca.Sparsity, i: int) -> ca.SX:
    """Wheel i's matrix of pattern ``sparsity`` from the lanes ``v`` (entry k*4 + wheel)."""
    return ca.SX(sparsity, ca.vertcat(*(v[k * 4 + i] for k in range(sparsity.nnz()))))


def implicit_parts(tire: TireParameters | TireStructure) -> tuple[ca.Function, ...]:
    """``(wheel_jac, mid, elim, final)``: the linearly implicit trapezoidal step.

    The step of :mod:`.fixed_step`'s ``linear_trapezoidal``, x+ = x + h*k with
    W k = f(x), W = I - h/2*J(x), J = d f/d x, W solved by its four wheel
    blocks and the Schur complement of the rest (:data:`REST`), as
    :func:`~.vehicle.vehicle_step_function` with ``solver="blocks"``; the
    elimination of each wheel's block runs in the wheel's lane:

    - ``wheel_jac(w_i, p_tire, p_vehicle) -> (o_i, j_i)``: ``wheel``'s output
      (:func:`vehicle_parts`) and the nonzeros of T_i, its Jacobian w.r.t.
      the inputs the state gives (:data:`WHEEL_STATE_INPUTS`);
    - ``mid(x, u, o, road, p_vehicle, h) -> (f, s0, fz, p, fo_z, fo_r)``
      (one vehicle): f of the rest, S0 = I - h/2*A (A = d f/d x of the rest
      with the tires' outputs held), and in lanes each wheel's f of its
      block, P_i = d w_i/d x_rest and d f/d o_i of its block's rows (F_i)
      and of the rest's (G_i);
    - ``elim(j, fo_z, fo_r, p, fz, h) -> (sc, rc, d, qz)`` (one wheel, the
      four in lanes): with c = h/2, M = F_i T_i and E = d w_i/d x_i (a
      constant: the wheel's own states are inputs of its tire), the block
      D = I - c M E inverted (:func:`~.fixed_step.block_solver`), d = D^-1 fz,
      Q = c D^-1 M P_i, the wheel's part of the Schur complement
      c G_i T_i (P_i + E Q) and of its right-hand side c G_i T_i E d;
    - ``final(x, f, s0, sc, rc, d, qz, h) -> x_next`` (one vehicle): the Schur
      complement S = S0 - the four wheels' parts, solved for k_rest by
      :func:`~.fixed_step.block_solver` (its 6 x 6 block, psi, vx, vy, r and
      the filter states, by Gaussian elimination without pivoting: S is
      I - h/2 times the rest's Jacobian with the wheels eliminated, its
      pivots near 1; schur_solver factors it by QR), each wheel's
      k = d + Q k_rest, and x + h*k.

    The chain rule is written where its terms are nonzero (the patterns
    of T, P, F and G); the four wheels share one pattern (their union), so
    the lanes run the same operations.

    Raises
    ------
    TMeasyError
        The right-hand side does not have the structure the elimination takes
        (a wheel's states reach the right-hand side other than through its
        tire's inputs).
    """
    pre, wheel, post = vehicle_parts(tire)
    ns, no = len(WHEEL_STATE_INPUTS), len(WHEEL_OUTPUTS)
    wi = ca.SX.sym("w", len(WHEEL_INPUTS))
    p_tire, p_vehicle = (
        ca.SX.sym("p_tire", wheel.nnz_in(1)),
        ca.SX.sym("p_vehicle", wheel.nnz_in(2)),
    )
    o_i = wheel(wi, p_tire, p_vehicle)
    T_pattern = ca.jacobian(o_i, wi[:ns]).sparsity()
    wheel_jac = ca.Function(
        "tmeasy_lanes_wheel_jac", [wi, p_tire, p_vehicle], [o_i, ca.jacobian(o_i, wi[:ns]).nz[:]],
        ["w", "p_tire", "p_vehicle"], ["o", "j"], {"cse": True},
    )  # fmt: skip
    # mid: the vehicle's own derivatives
    x, u, road, h = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("road", 4), ca.SX.sym("h")
    o, g = ca.SX.sym("o", 4 * no), ca.SX.sym("g", 2)
    c = GAMMA["linear_trapezoidal"] * h
    rest, blocks = list(REST), [list(b) for b in WHEEL_BLOCKS]
    w, g_x = pre(x, u, road, p_vehicle)
    f_held = post(x, u, g, o, p_vehicle)  # the tires' outputs and g held
    f = ca.substitute(f_held, g, g_x)
    A = ca.jacobian(f_held[rest], x[rest]) + ca.mtimes(
        ca.jacobian(f_held[rest], g), ca.jacobian(g_x, x[rest])
    )
    A = ca.substitute(A, g, g_x)
    inputs_of = [[k * 4 + i for k in range(ns)] for i in range(4)]
    outputs_of = [[k * 4 + i for k in range(no)] for i in range(4)]
    E = ca.jacobian(w[inputs_of[0]], x[blocks[0]])
    for i in range(4):
        E_i = ca.jacobian(w[inputs_of[i]], x[blocks[i]])
        others = [j for b, block in enumerate(blocks) if b != i for j in block]
        if (
            not E_i.is_constant()
            or ca.DM(E_i).sparsity() != ca.DM(E).sparsity()
            or float(ca.norm_inf(ca.DM(E_i) - ca.DM(E))) != 0.0
            or ca.jacobian(w[inputs_of[i]], x[others]).nnz()
            or ca.jacobian(f_held, x[blocks[i]]).nnz()
            or ca.jacobian(f_held[blocks[i]], x[rest]).nnz()
        ):
            raise TMeasyError(f"wheel {i}: its states reach the right-hand side past its tire")
    E = ca.DM(E)
    P = [ca.jacobian(w[inputs_of[i]], x[rest]) for i in range(4)]
    F = [ca.jacobian(f[blocks[i]], o[outputs_of[i]]) for i in range(4)]
    G = [ca.jacobian(f[rest], o[outputs_of[i]]) for i in range(4)]
    P_pattern, F_pattern, G_pattern = _union(P), _union(F), _union(G)
    S0 = ca.SX.eye(len(rest)) - c * A
    fz = ca.vertcat(*(f[blocks[i][r]] for r in range(4) for i in range(4)))
    mid = ca.Function(
        "tmeasy_lanes_mid", [x, u, o, road, p_vehicle, h],
        [f[rest], S0.nz[:], fz, _spread(P, P_pattern), _spread(F, F_pattern),
         _spread(G, G_pattern)],
        ["x", "u", "o", "road", "p_vehicle", "h"], ["f", "s0", "fz", "p", "fo_z", "fo_r"],
        {"cse": True},
    )  # fmt: skip
    # elim: one wheel's block
    j_s, p_s = ca.SX.sym("j", T_pattern.nnz()), ca.SX.sym("p", P_pattern.nnz())
    fo_z, fo_r = ca.SX.sym("fo_z", F_pattern.nnz()), ca.SX.sym("fo_r", G_pattern.nnz())
    fz_s = ca.SX.sym("fz", 4)
    T, P_i = ca.SX(T_pattern, j_s), ca.SX(P_pattern, p_s)
    F_i, G_i = ca.SX(F_pattern, fo_z), ca.SX(G_pattern, fo_r)
    M = ca.mtimes(F_i, T)
    solve = block_solver(ca.SX.eye(4) - c * ca.mtimes(M, E))
    D_inv = ca.horzcat(*(solve(ca.SX.eye(4)[:, k]) for k in range(4)))
    d = ca.mtimes(D_inv, fz_s)
    Q = c * ca.mtimes(D_inv, ca.mtimes(M, P_i))
    GT = ca.mtimes(G_i, T)
    sc = c * ca.mtimes(GT, P_i + ca.mtimes(E, Q))
    rc = c * ca.mtimes(GT, ca.mtimes(E, d))
    elim = ca.Function(
        "tmeasy_lanes_elim", [j_s, fo_z, fo_r, p_s, fz_s, h], [sc.nz[:], rc.nz[:], d, Q.nz[:]],
        ["j", "fo_z", "fo_r", "p", "fz", "h"], ["sc", "rc", "d", "qz"], {"cse": True},
    )  # fmt: skip
    # final: the Schur complement and the step
    f_rest, s0 = ca.SX.sym("f", len(rest)), ca.SX.sym("s0", S0.nnz())
    sc_s, rc_s = ca.SX.sym("sc", 4 * sc.nnz()), ca.SX.sym("rc", 4 * rc.nnz())
    d_s, qz_s = ca.SX.sym("d", 16), ca.SX.sym("qz", 4 * Q.nnz())
    S, b = ca.SX(S0.sparsity(), s0), f_rest
    for i in range(4):
        S -= _lane(sc_s, sc.sparsity(), i)
        b += _lane(rc_s, rc.sparsity(), i)
    k_rest = block_solver(S, "lu")(b)  # final in about 90 ns with LU, 250 with QR
    k = [None] * NX
    for a, j in enumerate(rest):
        k[j] = k_rest[a]
    for i in range(4):
        k_i = _lane(d_s, ca.Sparsity.dense(4, 1), i) + ca.mtimes(
            _lane(qz_s, Q.sparsity(), i), k_rest
        )
        for r, j in enumerate(blocks[i]):
            k[j] = k_i[r]
    final = ca.Function(
        "tmeasy_lanes_final", [x, f_rest, s0, sc_s, rc_s, d_s, qz_s, h], [x + h * ca.vertcat(*k)],
        ["x", "f", "s0", "sc", "rc", "d", "qz", "h"], ["x_next"], {"cse": True},
    )  # fmt: skip
    return wheel_jac, mid, elim, final


def _hoisted(tire: TireParameters | TireStructure, implicit: bool) -> tuple[Hoisted, ...]:
    """pre, wheel and post split by :func:`~.hoist.hoist`; with ``implicit`` also
    wheel_jac, mid, elim and final (final: its divisions shared only, h read from q[0])."""
    pre, wheel, post = vehicle_parts(tire)
    explicit = (
        hoist(pre, ("road", "p_vehicle")),
        hoist(wheel, ("p_tire", "p_vehicle")),
        hoist(post, ("p_vehicle",)),
    )
    if not implicit:
        return explicit
    wheel_jac, mid, elim, final = implicit_parts(tire)
    return (
        *explicit,
        hoist(wheel_jac, ("p_tire", "p_vehicle")),
        hoist(mid, ("road", "p_vehicle", "h")),
        hoist(elim, ("h",)),
        hoist(final, ()),
    )


#: The sines and cosines of the yaw angle (x[2]) and the steering angle (u[0]):
#: computed once per right-hand side (per call for the steering), read from ``trig``.
_TRIG = {
    (ca.OP_COS, 0, 2): "trig[0]",
    (ca.OP_SIN, 0, 2): "trig[1]",
    (ca.OP_COS, 1, 0): "trig[2]",
    (ca.OP_SIN, 1, 0): "trig[3]",
}


def _part(F: ca.Function, prefix: str, reads: dict, writes: dict, kind: str) -> str:
    """A part's C lines: ``reads[k]`` names input k's array, ``writes[k]`` output k's.

    ``kind`` is ``"wheel"`` (the loop over the L lanes: entry c of lane i at
    ``[c*L + i]`` of every input but q and of every output), ``"lanes"``
    (the same, no division deferred), ``"wheel2"`` (the same with lanes i
    and i + L/2 in one iteration: two chains of the tire side by side, which
    the scheduler interleaves), ``"pre"`` (one vehicle; its output ``w``,
    entry c*4 + wheel, at ``[c*L + wb + wheel]``) or ``"post"`` (its input
    ``o`` read so); ``"mid"`` and ``"final"`` (one vehicle, the inputs and
    outputs of :data:`_SPREAD` read and written so); ``"pre_soa"`` and
    ``"post_soa"`` are the loop over the V vehicles of a block in structures
    of arrays (entry j of vehicle v at ``[j*V + v]``, the wheels' entries at
    ``[c*L + wheel*V + v]``).  The last input, q, is invariant.
    """
    if kind == "wheel2":
        one = _lines_of(F, prefix, reads, writes, "wheel", "i")
        two = _lines_of(F, chr(ord(prefix) + 1), reads, writes, "wheel", "i + L / 2")
        return _loop([*one[0], *two[0]], [*one[1], *two[1]], "i", "L / 2")
    before, body = _lines_of(F, prefix, reads, writes, kind, "i")
    if kind in ("pre", "post", "mid", "final"):
        return "\n  ".join([*before, *body])
    if kind in ("wheel", "lanes"):
        return _loop(before, body, "i", "L")
    return _loop(before, body, "v", "V")


def _loop(before: list[str], body: list[str], index: str, stop: str) -> str:
    return "\n  ".join([
        *before,
        f"int {index};",
        "TMEASY_LANES_SIMD",
        f"for ({index} = 0; {index} < {stop}; ++{index}) {{",
        *(f"  {line}" for line in body),
        "}",
    ])  # fmt: skip


#: The inputs and outputs of each kind of part that hold the four wheels' entries
#: (entry c*4 + wheel at [c*L + wb + wheel]): (inputs, outputs).
_SPREAD = {
    "pre": ((), (0,)),
    "post": ((3,), ()),
    "mid": ((2,), (2, 3, 4, 5)),
    "final": ((3, 4, 5, 6), ()),
}


def _lines_of(F: ca.Function, prefix: str, reads: dict, writes: dict, kind: str, lane_i: str):
    """(invariant lines, body lines) of :func:`_part`; ``lane_i`` is the wheel's lane."""
    last = F.n_in() - 1
    soa = kind.endswith("_soa")
    lanes = kind in ("wheel", "lanes")
    spread_in, spread_out = _SPREAD.get(kind.removesuffix("_soa"), ((), ()))

    def lane(j: int) -> str:
        c, wheel = divmod(j, 4)
        return f"{c} * L + {wheel} * V + v" if soa else f"{c} * L + wb + {wheel}"

    def read(k: int, j: int) -> tuple[str, bool]:
        if lanes and k != last:
            return f"{reads[k]}[{j} * L + {lane_i}]", False
        if k in spread_in:
            return f"{reads[k]}[{lane(j)}]", False
        if soa and k != last:
            return f"{reads[k]}[{j} * V + v]", False
        return f"{reads[k]}[{j}]", k == last

    def write(key: tuple[int, int], value: str) -> str:
        k, j = key
        if lanes:
            return f"{writes[k]}[{j} * L + {lane_i}] = {value};"
        if k in spread_out:
            return f"{writes[k]}[{lane(j)}] = {value};"
        if soa:
            return f"{writes[k]}[{j} * V + v] = {value};"
        return f"{writes[k]}[{j}] = {value};"

    keys = [(k, j) for k in range(F.n_out()) for j in range(F.nnz_out(k))]
    given = None  # the parts whose inputs 0 and 1 are x and u
    if kind.removesuffix("_soa") in ("pre", "post", "mid"):
        given = {key: f"trig[{int(c[5:-1])} * V + v]" if soa else c for key, c in _TRIG.items()}
    fractions = FRACTIONS if kind == "wheel" else 0
    before, body = straight_lines(
        F, read, write, keys, prefix=prefix, given=given, fractions=fractions, parts=True
    )
    if kind == "wheel":  # the tire: its powers of two as scales, a / b and b / a by one division
        body = paired_quotients(scaled_lines(before, body))
    return before, body


#: Vehicles per block of the batch call, in structures of arrays: their 4*BLOCK
#: tires share one loop of lanes (8 was no faster).
BLOCK = 4

_TEMPLATE = """\
/* tmeasy_lanes: the two-track vehicle's fixed steps, the four tires in SIMD lanes.
   Written by tmeasy-sym (codegen.vehicle_lanes). */
#if defined(__GNUC__) && !defined(__clang__)
/* No traps observed (the blends if-convert); the first scheduling pass, before the
   registers are allocated, that GCC leaves off on x86 (with its register-pressure
   model): it interleaves the tire's independent chains around the divisions. */
#pragma GCC optimize("no-trapping-math", "schedule-insns", "sched-pressure")
#endif
#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#define TMEASY_LANES_SIMD _Pragma("omp simd")
#else
#define TMEASY_LANES_SIMD _Pragma("GCC ivdep")
#endif
#if defined(__x86_64__) && defined(__has_attribute)
#if __has_attribute(target_clones)
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
/* x86-64-v3: AVX2 and FMA (an "avx2" clone has no FMA) */
#define TMEASY_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define TMEASY_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif
#endif
#ifndef TMEASY_CLONES
#define TMEASY_CLONES
#endif

#define NX {nx}
#define NU {nu}
#define NQ {nq}
#define NW {nw}
#define NO {no}
#define B {block}
/* 1: the linearly implicit trapezoidal step too (vehicle_lanes(..., implicit=True)) */
#define TMEASY_LANES_IMPLICIT {implicit}

int tmeasy_lanes_openmp(void) {{
#ifdef _OPENMP
  return 1;
#else
  return 0;
#endif
}}
int tmeasy_lanes_nq(void) {{ return NQ; }}
int tmeasy_lanes_block(void) {{ return B; }}
int tmeasy_lanes_implicit(void) {{ return TMEASY_LANES_IMPLICIT; }}

/* Wheel loads and contact velocities of one vehicle: w (NW entries of each of the L
   lanes, this vehicle's four from lane wb), g = (gx, gy). */
static inline __attribute__((always_inline)) void
lanes_pre(const double *restrict x, const double *restrict u, const double *restrict qp,
          const double *restrict trig, double *restrict w, double *restrict g, const int L,
          const int wb) {{
  {pre}
}}

/* The equations of motion of one vehicle from its four lanes of o. */
static inline __attribute__((always_inline)) void
lanes_post(const double *restrict x, const double *restrict u, const double *restrict g,
           const double *restrict o, const double *restrict qo, const double *restrict trig,
           double *restrict f, const int L, const int wb) {{
  {post}
}}

/* cos and sin of a[0 ... n) into c and s: Cody and Waite's reduction by pi/2 in three
   parts of 33 bits (k * part exact for |k| < 2^20), fdlibm's polynomials of sin and
   cos on [-pi/4, pi/4] and the quadrant by blends: within about 2 units in the last
   place of libm's, the same operations in every lane (one vehicle and a block of them
   agree bit for bit), a loop the compiler vectorizes.  |a| > 1e5 (and NaN): libm's. */
static inline __attribute__((always_inline)) void
lanes_sincos(const int n, const double *restrict a, double *restrict c,
             double *restrict s) {{
  int i;
  TMEASY_LANES_SIMD
  for (i = 0; i < n; ++i) {{
    const double x = a[i];
    const double k = (x * 6.36619772367581382433e-01 + 6755399441055744.0) - 6755399441055744.0;
    const double r = ((x - k * 1.57079632673412561417e+00) - k * 6.07710050630396597660e-11) -
                     k * 2.02226624871116645580e-21;
    const double z = r * r;
    const double sr = r + z * r * (-1.66666666666666324348e-01 +
      z * (8.33333333332248946124e-03 + z * (-1.98412698298579493134e-04 +
      z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08 +
      z * 1.58969099521155010221e-10)))));
    const double cr = 1.0 - (0.5 * z - z * z * (4.16666666666666019037e-02 +
      z * (-1.38888888888741095749e-03 + z * (2.48015872894767294178e-05 +
      z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09 +
      z * -1.13596475577881948265e-11))))));
    /* m = k mod 4 in {{-2, ..., 2}}: sin(r + m pi/2), cos(r + m pi/2) */
    const double m = k - 4.0 * ((k * 0.25 + 6755399441055744.0) - 6755399441055744.0);
    const int odd = (m == 1.0) | (m == -1.0);
    const double s0 = odd ? cr : sr, c0 = odd ? sr : cr;
    s[i] = ((m < -0.5) | (m > 1.5)) ? -s0 : s0;
    c[i] = ((m > 0.5) | (m < -1.5)) ? -c0 : c0;
  }}
  for (i = 0; i < n; ++i)
    if (!(fabs(a[i]) <= 1e5)) {{
      c[i] = cos(a[i]);
      s[i] = sin(a[i]);
    }}
}}

/* lanes_sincos for the tests. */
void tmeasy_lanes_sincos(int n, const double *a, double *c, double *s) {{
  lanes_sincos(n, a, c, s);
}}

/* The V = B vehicles of a block in structures of arrays (entry j of vehicle v at
   [j*V + v], the wheels' entries at [c*L + wheel*V + v], L = 4*V): loops over the
   vehicles that the compiler vectorizes as the tires' loop. */
#define V B
TMEASY_CLONES __attribute__((noinline)) static void
lanes_pre_soa(const double *restrict x, const double *restrict u, const double *restrict qp,
              const double *restrict trig, double *restrict w, double *restrict g) {{
  const int L = 4 * V;
  {pre_soa}
}}
TMEASY_CLONES __attribute__((noinline)) static void
lanes_post_soa(const double *restrict x, const double *restrict u, const double *restrict g,
               const double *restrict o, const double *restrict qo, const double *restrict trig,
               double *restrict f) {{
  const int L = 4 * V;
  {post_soa}
}}

/* The tires, one per lane (L lanes): functions of their own, as GCC does not
   vectorize the loop once it is inlined into the right-hand side. */
#define LANES_WHEELS(NAME, LANES) \\
TMEASY_CLONES __attribute__((noinline)) \\
static void NAME(const double *restrict w, const double *restrict qw, double *restrict o) {{ \\
  const int L = LANES; \\
  LANES_WHEEL_BODY \\
}}
#define LANES_WHEEL_BODY {wheel_macro}
LANES_WHEELS(lanes_wheels1, 4)
#undef LANES_WHEEL_BODY
/* The block's lanes two vectors at a time (lanes i and i + L/2). */
#define LANES_WHEEL_BODY {wheel2_macro}
LANES_WHEELS(lanes_wheelsB, 4 * B)

{implicit_parts}
/* The right-hand side of one vehicle x[NX], u[NU] into f[NX]; su = cos and sin of
   its steering angle.  A function of its own, so that the step's variants share it. */
TMEASY_CLONES __attribute__((noinline)) static void
lanes_rhs1(const double *restrict x, const double *restrict u, const double *restrict su,
           const double *restrict q, double *restrict f) {{
  double w[NW * 4], g[2], o[NO * 4];
  double trig[4];
  lanes_sincos(1, x + 2, trig, trig + 1);
  trig[2] = su[0];
  trig[3] = su[1];
  lanes_pre(x, u, q + {q_pre}, trig, w, g, 4, 0);
  lanes_wheels1(w, q + {q_wheel}, o);
  lanes_post(x, u, g, o, q + {q_post}, trig, f, 4, 0);
}}

/* The right-hand sides of a block (x, u, f structures of arrays, su[v] and su[V + v]
   cos and sin of vehicle v's steering angle): the same operations as lanes_rhs1 in
   each lane. */
TMEASY_CLONES __attribute__((noinline)) static void
lanes_rhsB(const double *restrict x, const double *restrict u, const double *restrict su,
           const double *restrict q, double *restrict f) {{
  double w[NW * 4 * V], g[2 * V], o[NO * 4 * V], trig[4 * V];
  int v;
  lanes_sincos(V, x + 2 * V, trig, trig + V);
  for (v = 0; v < V; ++v) {{
    trig[2 * V + v] = su[v];
    trig[3 * V + v] = su[V + v];
  }}
  lanes_pre_soa(x, u, q + {q_pre}, trig, w, g);
  lanes_wheelsB(w, q + {q_wheel}, o);
  lanes_post_soa(x, u, g, o, q + {q_post}, trig, f);
}}
#define LANES_RHS_OF(b, x, u, su, q, f) \\
  ((b) == 1 ? lanes_rhs1(x, u, su, q, f) : lanes_rhsB(x, u, su, q, f))

/* One step of b vehicles (b = 1, or B in structures of arrays): x -> xn, u held, q
   from prepare (h = q[0]); scheme 0 explicit Euler, x + h*k1; 1 Heun,
   x + h/2*(k1 + k2); 2 the linearly implicit trapezoidal rule (b = 1 only). */
static inline __attribute__((always_inline)) void
lanes_step(const int scheme, const int b, const double *restrict x, const double *restrict u,
           const double *restrict su, const double *restrict q, double *restrict xn) {{
  const double h = q[0];
  double k1[NX * B];
  int j;
#if TMEASY_LANES_IMPLICIT
  if (scheme == 2) {{
    lanes_lintrap1(x, u, su, q, xn);
    return;
  }}
#endif
  LANES_RHS_OF(b, x, u, su, q, k1);
  if (scheme == 0) {{
    for (j = 0; j < NX * b; ++j) xn[j] = x[j] + h * k1[j];
  }} else {{
    double x1[NX * B], k2[NX * B];
    for (j = 0; j < NX * b; ++j) x1[j] = x[j] + h * k1[j];
    LANES_RHS_OF(b, x1, u, su, q, k2);
    const double h2 = h / 2;
    for (j = 0; j < NX * b; ++j) xn[j] = x[j] + h2 * (k1[j] + k2[j]);
  }}
}}

/* One step of one vehicle with scheme SCHEME. */
#define LANES_SINGLE(NAME, SCHEME) \\
TMEASY_CLONES \\
void NAME(const double *restrict x, const double *restrict u, const double *restrict q, \\
          double *restrict xn) {{ \\
  double su[2]; \\
  lanes_sincos(1, u, su, su + 1); \\
  lanes_step(SCHEME, 1, x, u, su, q, xn); \\
}}
LANES_SINGLE(tmeasy_lanes_euler, 0)
LANES_SINGLE(tmeasy_lanes_heun, 1)
#if TMEASY_LANES_IMPLICIT
LANES_SINGLE(tmeasy_lanes_linear_trapezoidal, 2)
#endif

/* k steps of b vehicles i0 ... i0 + b - 1 of the structures of arrays X, U (b = 1,
   or B: x, u a block's structures of arrays). */
static inline __attribute__((always_inline)) void
lanes_steps(const int scheme, const int b, long i0, long n, long k, double *restrict X,
            const double *restrict U, const double *restrict q) {{
  double x[NX * B], y[NX * B], u[NU * B], su[2 * B];
  long s;
  int j, v;
  for (j = 0; j < NX; ++j)
    for (v = 0; v < b; ++v) x[j * b + v] = X[j * n + i0 + v];
  for (j = 0; j < NU; ++j)
    for (v = 0; v < b; ++v) u[j * b + v] = U[j * n + i0 + v];
  lanes_sincos(b, u, su, su + b);
  for (s = 0; s + 1 < k; s += 2) {{
    lanes_step(scheme, b, x, u, su, q, y);
    lanes_step(scheme, b, y, u, su, q, x);
  }}
  if (s < k) {{
    lanes_step(scheme, b, x, u, su, q, y);
    for (j = 0; j < NX * b; ++j) x[j] = y[j];
  }}
  for (j = 0; j < NX; ++j)
    for (v = 0; v < b; ++v) X[j * n + i0 + v] = x[j * b + v];
}}

/* Unit t of the batch, k steps: with one q for all (q_stride 0), units 0 ... blocks - 1
   are the blocks of B vehicles (their 4*B tires in one loop of lanes), the rest one
   vehicle each; q of vehicle i at q + i*q_stride. */
#define LANES_UNIT(NAME, SCHEME) \\
TMEASY_CLONES \\
static void NAME(long t, long blocks, long n, long k, double *restrict X, \\
                 const double *restrict U, const double *restrict q, long q_stride) {{ \\
  if (t < blocks) {{ \\
    lanes_steps(SCHEME, B, t * B, n, k, X, U, q); \\
  }} else {{ \\
    long i = blocks * B + (t - blocks); \\
    lanes_steps(SCHEME, 1, i, n, k, X, U, q + i * q_stride); \\
  }} \\
}}
LANES_UNIT(lanes_unit_euler, 0)
LANES_UNIT(lanes_unit_heun, 1)
#if TMEASY_LANES_IMPLICIT
LANES_UNIT(lanes_unit_lintrap, 2) /* one vehicle a unit (no blocks, below) */
#endif

static void lanes_unit(int scheme, long t, long blocks, long n, long k, double *X,
                       const double *U, const double *q, long q_stride) {{
  if (scheme == 0)
    lanes_unit_euler(t, blocks, n, k, X, U, q, q_stride);
  else if (scheme == 1)
    lanes_unit_heun(t, blocks, n, k, X, U, q, q_stride);
#if TMEASY_LANES_IMPLICIT
  else
    lanes_unit_lintrap(t, blocks, n, k, X, U, q, q_stride);
#endif
}}

/* The batch call: scheme 0 (explicit Euler), 1 (Heun) or 2 (the linearly implicit
   trapezoidal rule, one vehicle at a time), n vehicles, k steps.  The threads take
   units in turn (dynamic schedule: a thread on a core that other work shares takes
   fewer); each vehicle's steps are the same whoever takes them. */
void tmeasy_lanes_batch(int scheme, long n, long k, double *X, const double *U,
                        const double *q, long q_stride, int threads) {{
  const long blocks = q_stride == 0 && scheme != 2 ? n / B : 0;
  const long units = blocks + (n - blocks * B);
  long t;
#ifdef _OPENMP
  if (threads > 1 && units > 1) {{
    #pragma omp parallel for num_threads(threads) schedule(dynamic, 4)
    for (t = 0; t < units; ++t) lanes_unit(scheme, t, blocks, n, k, X, U, q, q_stride);
    return;
  }}
#endif
  (void)threads;
  for (t = 0; t < units; ++t) lanes_unit(scheme, t, blocks, n, k, X, U, q, q_stride);
}}
"""

#: The implicit step's parts and the step of one vehicle (:func:`implicit_parts`), in
#: :data:`_TEMPLATE` where the kernel has them (``vehicle_lanes(..., implicit=True)``).
_IMPLICIT_TEMPLATE = """\
/* The four tires with their Jacobians w.r.t. the inputs the state gives (wheel_jac:
   o and the nonzeros jo of each lane), one per lane. */
TMEASY_CLONES __attribute__((noinline)) static void
lanes_wheels_jac(const double *restrict w, const double *restrict qj, double *restrict o,
                 double *restrict jo) {{
  const int L = 4;
  {wheel_jac}
}}

/* The linearly implicit trapezoidal step's parts (implicit_parts): mid, one vehicle's
   derivatives (the four wheels' in lanes); elim, each wheel's block eliminated (a
   loop over the four lanes); final, the Schur complement solved and the step. */
TMEASY_CLONES __attribute__((noinline)) static void
lanes_mid(const double *restrict x, const double *restrict u, const double *restrict o,
          const double *restrict qm, const double *restrict trig, double *restrict fr,
          double *restrict s0, double *restrict fz, double *restrict pw, double *restrict foz,
          double *restrict forr) {{
  const int L = 4, wb = 0;
  {mid}
}}
TMEASY_CLONES __attribute__((noinline)) static void
lanes_elim(const double *restrict jo, const double *restrict foz, const double *restrict forr,
           const double *restrict pw, const double *restrict fz, const double *restrict qe,
           double *restrict sc, double *restrict rc, double *restrict d, double *restrict qz) {{
  const int L = 4;
  {elim}
}}
TMEASY_CLONES __attribute__((noinline)) static void
lanes_final(const double *restrict x, const double *restrict fr, const double *restrict s0,
            const double *restrict sc, const double *restrict rc, const double *restrict d,
            const double *restrict qz, const double *restrict q, double *restrict xn) {{
  const int L = 4, wb = 0;
  {final}
}}

/* The linearly implicit trapezoidal step of one vehicle x -> xn (su = cos and sin of
   its steering angle). */
TMEASY_CLONES __attribute__((noinline)) static void
lanes_lintrap1(const double *restrict x, const double *restrict u, const double *restrict su,
               const double *restrict q, double *restrict xn) {{
  double w[NW * 4], g[2], o[NO * 4], jo[{nj} * 4], trig[4];
  double fr[{n_fr}], s0[{n_s0}], fz[4 * 4], pw[{n_p} * 4], foz[{n_foz} * 4], forr[{n_for} * 4];
  double sc[{n_sc} * 4], rc[{n_rc} * 4], d[4 * 4], qz[{n_qz} * 4];
  lanes_sincos(1, x + 2, trig, trig + 1);
  trig[2] = su[0];
  trig[3] = su[1];
  lanes_pre(x, u, q + {q_pre}, trig, w, g, 4, 0);
  lanes_wheels_jac(w, q + {q_wheel_jac}, o, jo);
  lanes_mid(x, u, o, q + {q_mid}, trig, fr, s0, fz, pw, foz, forr);
  lanes_elim(jo, foz, forr, pw, fz, q + {q_elim}, sc, rc, d, qz);
  lanes_final(x, fr, s0, sc, rc, d, qz, q, xn);
}}

"""


def _implicit_c(parts: tuple, offsets: list[int]) -> str:
    """:data:`_IMPLICIT_TEMPLATE` filled in: the implicit parts' C and sizes."""
    wheel_jac, mid, elim, final = parts[3:]
    return _IMPLICIT_TEMPLATE.format(**{
        "q_pre": offsets[0],
        "q_wheel_jac": offsets[3],
        "q_mid": offsets[4],
        "q_elim": offsets[5],
        "nj": wheel_jac.prepared.nnz_out(1),
        **{f"n_{n}": mid.prepared.nnz_out(k) for k, n in enumerate(("fr", "s0"))},
        **{f"n_{n}": mid.prepared.nnz_out(k) // 4 for k, n in ((3, "p"), (4, "foz"), (5, "for"))},
        **{f"n_{n}": elim.prepared.nnz_out(k) for k, n in ((0, "sc"), (1, "rc"), (3, "qz"))},
        # no division deferred: the Jacobian's products of fractions cost more than
        # the divisions they save (about 430 ns for the four tires instead of 550)
        "wheel_jac": _part(wheel_jac.prepared, "w", {0: "w", 1: "qj"}, {0: "o", 1: "jo"}, "lanes"),
        "mid": _part(
            mid.prepared,
            "m",
            {0: "x", 1: "u", 2: "o", 3: "qm"},
            {0: "fr", 1: "s0", 2: "fz", 3: "pw", 4: "foz", 5: "forr"},
            "mid",
        ),
        "elim": _part(
            elim.prepared,
            "e",
            {0: "jo", 1: "foz", 2: "forr", 3: "pw", 4: "fz", 5: "qe"},
            {0: "sc", 1: "rc", 2: "d", 3: "qz"},
            "lanes",
        ),
        "final": _part(
            final.prepared,
            "f",
            {0: "x", 1: "fr", 2: "s0", 3: "sc", 4: "rc", 5: "d", 6: "qz", 7: "q", 8: "q"},
            {0: "xn"},
            "final",
        ),
    })  # fmt: skip


def lanes_source(
    tire: TireParameters | TireStructure, implicit: bool = False
) -> tuple[str, tuple]:
    """C of the lane kernel (module docstring) and its hoisted parts: pre, wheel and
    post; with ``implicit`` the linearly implicit step too (and its four parts)."""
    parts = _hoisted(tire, implicit)
    pre, wheel, post = parts[:3]
    offsets = list(accumulate((1, *(part.size for part in parts))))
    wheel_c = _part(wheel.prepared, "w", {0: "w", 1: "qw"}, {0: "o"}, "wheel")
    wheel2_c = _part(wheel.prepared, "w", {0: "w", 1: "qw"}, {0: "o"}, "wheel2")
    source = _TEMPLATE.format(
        nx=NX,
        nu=NU,
        nq=offsets[-1],
        nw=len(WHEEL_INPUTS),
        no=len(WHEEL_OUTPUTS),
        block=BLOCK,
        implicit=int(implicit),
        q_pre=offsets[0],
        q_wheel=offsets[1],
        q_post=offsets[2],
        implicit_parts=_implicit_c(parts, offsets) if implicit else "",
        wheel_macro=" \\\n  ".join(wheel_c.split("\n  ")),
        wheel2_macro=" \\\n  ".join(wheel2_c.split("\n  ")),
        pre=_part(pre.prepared, "p", {0: "x", 1: "u", 2: "qp"}, {0: "w", 1: "g"}, "pre"),
        post=_part(
            post.prepared, "o", {0: "x", 1: "u", 2: "g", 3: "o", 4: "qo"}, {0: "f"}, "post"
        ),
        pre_soa=_part(pre.prepared, "p", {0: "x", 1: "u", 2: "qp"}, {0: "w", 1: "g"}, "pre_soa"),
        post_soa=_part(
            post.prepared, "o", {0: "x", 1: "u", 2: "g", 3: "o", 4: "qo"}, {0: "f"}, "post_soa"
        ),
    )
    return source, parts


_DOUBLES = ctypes.POINTER(ctypes.c_double)


def _pointer(a: np.ndarray):
    return a.ctypes.data_as(_DOUBLES)


#: The C single step of each scheme of :data:`LANE_SCHEMES`.
_STEPS = ("tmeasy_lanes_euler", "tmeasy_lanes_heun", "tmeasy_lanes_linear_trapezoidal")


def _scheme(scheme: str) -> int:
    if scheme not in LANE_SCHEMES:
        raise ParameterError("scheme", scheme, f"must be one of {', '.join(LANE_SCHEMES)}")
    return LANE_SCHEMES.index(scheme)


@dataclass(frozen=True, slots=True)
class VehicleLanes:
    """A loaded lane kernel (:func:`vehicle_lanes`): the schemes of :data:`LANE_SCHEMES`.

    Attributes
    ----------
    path : Path
        The shared library.
    openmp : bool
        Whether the batch call runs OpenMP threads.
    nq : int
        Size of q (:meth:`prepare`).
    block : int
        Vehicles whose tires share one loop of lanes in the batch call.
    implicit : bool
        Whether the kernel has the linearly implicit trapezoidal step
        (``vehicle_lanes(..., implicit=True)``); without it, explicit Euler and
        Heun only.
    """

    path: Path
    openmp: bool
    nq: int
    block: int
    implicit: bool
    _parts: tuple = field(repr=False)
    _library: object = field(repr=False)

    def prepare(self, road, p_tire, p_vehicle, h: float) -> np.ndarray:
        """q of the road values, the tire and vehicle vectors and the step h [s] (once per run)."""
        if not 0 < float(h) < np.inf:
            raise ParameterError("h", h, "must be a finite number > 0 [s]")
        pre, wheel, post = self._parts[:3]
        values = [
            [float(h)],
            pre.prepare(road, p_vehicle),
            wheel.prepare(p_tire, p_vehicle),
            post.prepare(p_vehicle),
        ]
        if self.implicit:
            wheel_jac, mid, elim, _ = self._parts[3:]
            values += [
                wheel_jac.prepare(p_tire, p_vehicle),
                mid.prepare(road, p_vehicle, float(h)),
                elim.prepare(float(h)),
            ]
        q = np.concatenate([np.asarray(v, dtype=float).ravel() for v in values])
        if q.size != self.nq:
            raise ParameterError("q", q.size, f"the kernel takes {self.nq} values")
        return q

    def _code(self, scheme: str) -> int:
        code = _scheme(scheme)
        if code == 2 and not self.implicit:
            raise ParameterError(
                "scheme", scheme, "needs the kernel with the implicit step: "
                "vehicle_lanes(tire, implicit=True)",
            )  # fmt: skip
        return code

    def step(self, x, u, q, scheme: str = "heun") -> np.ndarray:
        """One step of one vehicle: the 24 states after h (``q`` from :meth:`prepare`)."""
        code = self._code(scheme)
        x, u, q = (np.ascontiguousarray(a, dtype=np.float64).ravel() for a in (x, u, q))
        _check(x, NX, "x"), _check(u, NU, "u"), _check(q, self.nq, "q")
        out = np.empty(NX)
        call = getattr(self._library, _STEPS[code])
        call(_pointer(x), _pointer(u), _pointer(q), _pointer(out))
        return out

    def batch(self, X, U, q, k: int = 1, *, scheme: str = "heun", threads: int = 1) -> np.ndarray:
        """N vehicles stepped ``k`` times with their controls held.

        Parameters
        ----------
        X : array (24, N)
            States, one column per vehicle.
        U : array (9, N)
            Controls, one column per vehicle (held over the k steps).
        q : array (nq,) or (N, nq)
            One q for every vehicle, or one per vehicle (:meth:`prepare`).
        k : int
            Steps (>= 0).
        scheme : str
            ``"heun"`` (default), ``"explicit_euler"`` or ``"linear_trapezoidal"``
            (one vehicle at a time).
        threads : int
            OpenMP threads (taking blocks of vehicles in turn).

        Returns
        -------
        ndarray (24, N): the states after k steps (a new array).
        """
        code = self._code(scheme)
        X = np.array(X, dtype=np.float64, order="C", copy=True)
        if X.ndim != 2 or X.shape[0] != NX:
            raise ParameterError("X", X.shape, f"must be ({NX}, N)")
        n = X.shape[1]
        U = np.ascontiguousarray(U, dtype=np.float64)
        if U.shape != (NU, n):
            raise ParameterError("U", U.shape, f"must be ({NU}, {n})")
        q = np.ascontiguousarray(q, dtype=np.float64)
        if q.shape == (self.nq,):
            stride = 0
        elif q.shape == (n, self.nq):
            stride = self.nq
        else:
            raise ParameterError("q", q.shape, f"must be ({self.nq},) or ({n}, {self.nq})")
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise ParameterError("k", k, "must be an integer >= 0")
        if n and k:
            self._library.tmeasy_lanes_batch(
                code, n, int(k), _pointer(X), _pointer(U), _pointer(q), stride,
                max(1, int(threads)),
            )  # fmt: skip
        return X


def _check(a: np.ndarray, size: int, name: str) -> None:
    if a.size != size:
        raise ParameterError(name, a.size, f"must have {size} entries")


def vehicle_lanes(
    tire: TireParameters | TireStructure, compiler: str | None = None, *, implicit: bool = False
) -> VehicleLanes:
    """The lane kernel of ``tire``'s structure (any values of it), from the kernel cache.

    Explicit Euler and Heun; with ``implicit`` the linearly implicit
    trapezoidal step too, in a kernel of its own (its parts take some 160 kB
    more C, which the explicit kernel's users neither build nor load: the
    explicit steps stay as fast as they were).

    Raises
    ------
    ParameterError
        No C compiler (field ``CC``).
    KernelBuildError
        The compiler failed, or the cache folder cannot be written.
    """
    source, parts = lanes_source(tire, implicit)
    steps = _STEPS if implicit else _STEPS[:2]

    def load(path: Path) -> ctypes.CDLL:
        library = ctypes.CDLL(str(path))
        for name in ("tmeasy_lanes_openmp", "tmeasy_lanes_nq", "tmeasy_lanes_block",
                     "tmeasy_lanes_implicit"):  # fmt: skip
            getattr(library, name).restype = ctypes.c_int
        for name in steps:
            getattr(library, name).restype = None
            getattr(library, name).argtypes = [_DOUBLES] * 4
        library.tmeasy_lanes_sincos.restype = None
        library.tmeasy_lanes_sincos.argtypes = [ctypes.c_int, *[_DOUBLES] * 3]
        library.tmeasy_lanes_batch.restype = None
        library.tmeasy_lanes_batch.argtypes = [
            *(ctypes.c_int, ctypes.c_long, ctypes.c_long, _DOUBLES, _DOUBLES, _DOUBLES),
            *(ctypes.c_long, ctypes.c_int),
        ]
        return library

    what = "the vehicle's lane kernel (explicit Euler and Heun" + (
        ", linearly implicit trapezoidal)" if implicit else ")"
    )
    library = load_compiled("tmeasy_lanes", source, load, compiler, what=what, level=LEVEL)
    return VehicleLanes(
        path=Path(library._name),
        openmp=bool(library.tmeasy_lanes_openmp()),
        nq=int(library.tmeasy_lanes_nq()),
        block=int(library.tmeasy_lanes_block()),
        implicit=bool(library.tmeasy_lanes_implicit()),
        _parts=parts,
        _library=library,
    )


_BENCH = """\
/* bench_lanes.c: the lane kernel's single steps [ns per call, best of 60 loops of n/20
   calls] and its batch call [vehicle-steps per second, best of 25] on 1 and 2 threads:
   short loops, many of them, so that the best is one no other work on a shared
   machine interrupted (on two threads, a call of 10 ms needs both cores).
   Written by tmeasy-sym.  Prints "NAME VALUE" lines. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "lanes.c"

typedef void (*lanes_fun)(const double *, const double *, const double *, double *);
static double sink = 0.0;
static const double q[NQ] = {%(q)s};

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double per_call(lanes_fun f, double *x, const double *u, long n) {
  double base = x[3], best = 1e300, t, out[NX];
  long i, m = n / 20 > 0 ? n / 20 : 1;
  int run;
  for (run = 0; run < 60; ++run) {
    t = now();
    for (i = 0; i < m; ++i) {
      x[3] = base * (1.0 + 1e-9 * (double)(i & 1023));
      f(x, u, q, out);
      sink += out[3];
    }
    t = (now() - t) / (double)m;
    if (t < best) best = t;
  }
  x[3] = base;
  return best;
}

static double rate(int scheme, const double *x, const double *u, long n, long k, int threads) {
  double *X = malloc(sizeof(double) * NX * n), *U = malloc(sizeof(double) * NU * n);
  double best = 1e300, t;
  long i;
  int j, run;
  for (run = 0; run < 25; ++run) {
    for (i = 0; i < n; ++i) {
      for (j = 0; j < NX; ++j) X[j * n + i] = x[j] * (1.0 + 1e-6 * (double)(i & 255));
      for (j = 0; j < NU; ++j) U[j * n + i] = u[j];
    }
    t = now();
    tmeasy_lanes_batch(scheme, n, k, X, U, q, 0, threads);
    t = now() - t;
    sink += X[3 * n];
    if (t < best) best = t;
  }
  free(X);
  free(U);
  return (double)n * (double)k / best;
}

int main(int argc, char **argv) {
  long n = argc > 1 ? atol(argv[1]) : 200000L;
  long vehicles = argc > 2 ? atol(argv[2]) : 4096L, k = argc > 3 ? atol(argv[3]) : 25L;
  double x[NX] = {%(x)s};
  const double u[NU] = {%(u)s};
  int threads;
#if TMEASY_LANES_IMPLICIT /* the implicit kernel: its own step */
  printf("tmeasy_lanes_linear_trapezoidal_ns %%.6g\\n",
         1e9 * per_call(tmeasy_lanes_linear_trapezoidal, x, u, n));
  (void)threads, (void)vehicles, (void)k, (void)rate;
#else
  printf("tmeasy_lanes_euler_ns %%.6g\\n", 1e9 * per_call(tmeasy_lanes_euler, x, u, n));
  printf("tmeasy_lanes_heun_ns %%.6g\\n", 1e9 * per_call(tmeasy_lanes_heun, x, u, n));
  for (threads = 1; threads <= 2; ++threads) {
    printf("batch_euler_%%d_per_s %%.6g\\n", threads, rate(0, x, u, vehicles, k, threads));
    printf("batch_heun_%%d_per_s %%.6g\\n", threads, rate(1, x, u, vehicles, k, threads));
  }
#endif
  return sink == 12345.678;
}
"""


def lanes_bench(
    directory,
    *,
    tire: TireParameters,
    vehicle: TwoTrackParameters,
    x,
    u,
    h: float = 1e-3,
    calls: int = 200_000,
    vehicles: int = 4096,
    steps: int = 25,
) -> dict[str, float]:
    """Compile and time the lane kernel in C at the state ``x`` and controls ``u``.

    The two benchmark programs are built in ``directory``'s folders
    ``explicit`` and ``implicit`` (``directory`` is made if it is not there).

    Keys ``tmeasy_lanes_euler``, ``tmeasy_lanes_heun`` and
    ``tmeasy_lanes_linear_trapezoidal`` [ns per single step, the best of 60
    loops of ``calls``/20 calls], ``batch_euler_T`` and
    ``batch_heun_T`` [vehicle-steps per second of the batch call, ``vehicles``
    vehicles stepped ``steps`` times, the best of 25 calls, T = 1, 2 threads]:
    the explicit steps and the batch from the explicit kernel, the implicit
    step from the implicit one (:func:`vehicle_lanes`), each as its user gets
    it.  Built at ``-O3 -fno-math-errno`` with OpenMP where the compiler has
    it, as the cached kernels.

    Raises
    ------
    ParameterError
        No C compiler.
    BuildError
        The compiler failed.
    SimulationError
        The program failed.
    """
    cc = compilers.required_compiler()
    values = {}
    Path(directory).mkdir(parents=True, exist_ok=True)  # the two programs' folders go in it
    for implicit in (False, True):  # the explicit kernel's steps, the implicit kernel's own
        kernel = vehicle_lanes(tire, implicit=implicit)
        q = kernel.prepare([0.0, 0.0, 1.0, 1.0], tire_vector(tire), vehicle_vector(vehicle), h)
        out = Path(directory) / ("implicit" if implicit else "explicit")
        program = {"q": _numbers(q), "x": _numbers(x), "u": _numbers(u)}
        with atomic_folder(out) as temp:
            (temp / "lanes.c").write_text(lanes_source(tire, implicit)[0])
            (temp / "bench_lanes.c").write_text(_BENCH % program)
        _build_bench(cc, out)
        run = subprocess.run(
            [str(out / "bench_lanes"), str(calls), str(vehicles), str(steps)],
            capture_output=True,
            text=True,
        )
        if run.returncode != 0:
            raise SimulationError(f"the lane benchmark failed: {run.stderr.strip()}")
        for key, value in map(str.split, run.stdout.splitlines()):
            values[key.removesuffix("_ns").removesuffix("_per_s")] = float(value)
    return values


def _numbers(values) -> str:
    """C initializers of ``values`` (doubles, exactly)."""
    return ", ".join(repr(float(v)) for v in values)


def _build_bench(cc: str, out: Path) -> None:
    """Compile ``out``'s bench_lanes.c as the cached kernel is, OpenMP where there is one."""
    flags = compilers.optimization_flags(LEVEL)
    done = None
    for extra in ((OPENMP_FLAG,), ()):
        command = [cc, *flags, *extra, "-o", "bench_lanes", "bench_lanes.c", "-lm"]
        done = subprocess.run(command, cwd=out, capture_output=True, text=True)
        if done.returncode == 0:
            return
    raise compilers.BuildError(f"building the lane benchmark failed: {done.stderr.strip()}")
