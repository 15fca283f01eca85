"""The two-track vehicle's explicit step with its four tires in SIMD lanes.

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
22, the paper tire 4 instead of 9.  The cosines and sines of the yaw and
steering angles are the kernel's own (``lanes_sincos``: Cody and Waite's
reduction, fdlibm's polynomials, within 2.3e-16 of libm's; libm's beyond
1e5 rad), a loop that vectorizes over vehicles.  The schemes are explicit
Euler and Heun (:data:`LANE_SCHEMES`), written as :mod:`.fixed_step` writes
them (``x + h*k1``, ``x + h/2*(k1 + k2)``); the results are those of
:func:`~tmeasy_sym.codegen.vehicle.vehicle_step_function` to rounding
(``tests/unit/test_vehicle_lanes.py``: within 1e-12 of each state's scale;
about 4e-16 at the states it steps).

The same C holds the batch call ``tmeasy_lanes_batch``: N vehicles, each
its own state, controls and (optionally) q, stepped k times with the
controls held; the arrays are structures of arrays (state j of vehicle i at
``j*N + i``).  With one q for all, the vehicles go in blocks of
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

from ..errors import ParameterError, SimulationError
from ..files import atomic_folder
from ..laws.vehicle_loads import LEFT, WHEELS, gravity_in_body, wheel_loads, wheel_positions
from ..model.functions import tire_vector
from ..model.vehicle import CONTROLS, assemble, close, split_state, state_size, wheel_tire
from ..model.wheel import brake_torque
from ..params.layout import ParameterValues, TireStructure, TireValues, tire_layout
from ..params.parameters import TireParameters
from ..params.vehicles import TwoTrackParameters, vehicle_layout, vehicle_vector
from . import compiler as compilers
from .fixed_step import GAMMA, schur_solver
from .hoist import Hoisted, hoist
from .kernel_cache import OPENMP_FLAG, load_compiled
from .soa_emit import straight_lines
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


def implicit_parts(tire: TireParameters | TireStructure) -> tuple[ca.Function, ca.Function]:
    """``(wheel_jac, implicit)``: the linearly implicit trapezoidal step in two SX Functions.

    - ``wheel_jac(w_i, p_tire, p_vehicle) -> (o_i, j_i)``: ``wheel``'s output
      (:func:`vehicle_parts`) and the nonzeros of its Jacobian w.r.t. the
      wheel's inputs that the state gives (:data:`WHEEL_STATE_INPUTS`), in
      CasADi's order (column by column);
    - ``implicit(x, u, o, j, road, p_vehicle, h) -> x_next``: ``pre`` and
      ``post`` again with their Jacobians, the Jacobian of the right-hand
      side by the chain rule (J = d post/d x + d post/d g d g/d x + the sum
      over the wheels of d post/d o_i j_i d w_i/d x: written only where its
      terms are nonzero), W = I - h/2 J and the step x + h W^-1 f(x), W
      solved by its four wheel blocks and the Schur complement of the rest
      (:func:`~.fixed_step.schur_solver` of
      :data:`~.vehicle.WHEEL_BLOCKS`): :mod:`.fixed_step`'s
      ``linear_trapezoidal``; ``o`` and ``j`` hold the four wheels' entries
      (entry ``c*4 + wheel``).
    """
    pre, wheel, post = vehicle_parts(tire)
    ns = len(WHEEL_STATE_INPUTS)
    wi = ca.SX.sym("w", len(WHEEL_INPUTS))
    p_tire, p_vehicle = (
        ca.SX.sym("p_tire", wheel.nnz_in(1)),
        ca.SX.sym("p_vehicle", wheel.nnz_in(2)),
    )
    o_i = wheel(wi, p_tire, p_vehicle)
    jac = ca.jacobian(o_i, wi[:ns])
    wheel_jac = ca.Function(
        "tmeasy_lanes_wheel_jac", [wi, p_tire, p_vehicle], [o_i, jac.nz[:]],
        ["w", "p_tire", "p_vehicle"], ["o", "j"], {"cse": True},
    )  # fmt: skip
    nj, no = jac.nnz(), len(WHEEL_OUTPUTS)
    x, u, road, h = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("road", 4), ca.SX.sym("h")
    o, j, g = ca.SX.sym("o", 4 * no), ca.SX.sym("j", 4 * nj), ca.SX.sym("g", 2)
    w, g_x = pre(x, u, road, p_vehicle)
    f = post(x, u, g, o, p_vehicle)
    f_o = ca.jacobian(f, o)
    J = ca.jacobian(f, x) + ca.mtimes(ca.jacobian(f, g), ca.jacobian(g_x, x))
    w_x = ca.jacobian(w, x)
    for i in range(4):
        j_i = ca.SX(jac.sparsity(), ca.vertcat(*(j[c * 4 + i] for c in range(nj))))
        f_oi = f_o[:, [c * 4 + i for c in range(no)]]
        J += ca.mtimes(ca.mtimes(f_oi, j_i), w_x[[c * 4 + i for c in range(ns)], :])
    J, f = (ca.substitute(a, g, g_x) for a in (J, f))
    W = ca.SX.eye(NX) - GAMMA["linear_trapezoidal"] * h * J
    x_next = x + h * schur_solver(W, WHEEL_BLOCKS)(f)
    implicit = ca.Function(
        "tmeasy_lanes_implicit", [x, u, o, j, road, p_vehicle, h], [x_next],
        ["x", "u", "o", "j", "road", "p_vehicle", "h"], ["x_next"], {"cse": True},
    )  # fmt: skip
    return wheel_jac, implicit


def _hoisted(tire: TireParameters | TireStructure) -> tuple[Hoisted, ...]:
    """pre, wheel, post, wheel_jac and implicit split by :func:`~.hoist.hoist`."""
    pre, wheel, post = vehicle_parts(tire)
    wheel_jac, implicit = implicit_parts(tire)
    return (
        hoist(pre, ("road", "p_vehicle")),
        hoist(wheel, ("p_tire", "p_vehicle")),
        hoist(post, ("p_vehicle",)),
        hoist(wheel_jac, ("p_tire", "p_vehicle")),
        hoist(implicit, ("road", "p_vehicle", "h")),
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
    ``[c*L + i]`` of the first input and the output), ``"wheel2"`` (the same
    with lanes i and i + L/2 in one iteration: two chains of the tire side
    by side, which the scheduler interleaves), ``"pre"`` (one vehicle; its
    output ``w``, entry c*4 + wheel, at ``[c*L + wb + wheel]``) or
    ``"post"`` (its input ``o`` read so); ``"pre_soa"`` and ``"post_soa"``
    are the loop over the V vehicles of a block in structures of arrays
    (entry j of vehicle v at ``[j*V + v]``, the wheels' entries at
    ``[c*L + wheel*V + v]``).  The last input, q, is invariant.
    """
    if kind == "wheel2":
        one = _lines_of(F, prefix, reads, writes, "wheel", "i")
        two = _lines_of(F, chr(ord(prefix) + 1), reads, writes, "wheel", "i + L / 2")
        return _loop([*one[0], *two[0]], [*one[1], *two[1]], "i", "L / 2")
    before, body = _lines_of(F, prefix, reads, writes, kind, "i")
    if kind in ("pre", "post", "implicit"):
        return "\n  ".join([*before, *body])
    if kind == "wheel":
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


def _lines_of(F: ca.Function, prefix: str, reads: dict, writes: dict, kind: str, lane_i: str):
    """(invariant lines, body lines) of :func:`_part`; ``lane_i`` is the wheel's lane."""
    last = F.n_in() - 1
    soa = kind.endswith("_soa")
    spread = {"pre": ("out", (0,)), "post": ("in", (3,)), "implicit": ("in", (2, 3))}.get(
        kind.removesuffix("_soa")
    )

    def lane(j: int) -> str:
        c, wheel = divmod(j, 4)
        return f"{c} * L + {wheel} * V + v" if soa else f"{c} * L + wb + {wheel}"

    def read(k: int, j: int) -> tuple[str, bool]:
        if kind == "wheel" and k == 0:
            return f"{reads[k]}[{j} * L + {lane_i}]", False
        if spread and spread[0] == "in" and k in spread[1]:
            return f"{reads[k]}[{lane(j)}]", False
        if soa and k != last:
            return f"{reads[k]}[{j} * V + v]", False
        return f"{reads[k]}[{j}]", k == last

    def write(key: tuple[int, int], value: str) -> str:
        k, j = key
        if kind == "wheel":
            return f"{writes[k]}[{j} * L + {lane_i}] = {value};"
        if spread and spread[0] == "out" and k in spread[1]:
            return f"{writes[k]}[{lane(j)}] = {value};"
        if soa:
            return f"{writes[k]}[{j} * V + v] = {value};"
        return f"{writes[k]}[{j}] = {value};"

    keys = [(k, j) for k in range(F.n_out()) for j in range(F.nnz_out(k))]
    given = None
    if kind != "wheel":
        given = {key: f"trig[{int(c[5:-1])} * V + v]" if soa else c for key, c in _TRIG.items()}
    fractions = FRACTIONS if kind == "wheel" else 0
    return straight_lines(F, read, write, keys, prefix=prefix, given=given, fractions=fractions)


#: Vehicles per block of the batch call, in structures of arrays: their 4*BLOCK
#: tires share one loop of lanes (8 was no faster).
BLOCK = 4

_TEMPLATE = """\
/* tmeasy_lanes: the two-track vehicle's explicit steps, the four tires in SIMD lanes.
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
#define NJ {nj}
#define B {block}

int tmeasy_lanes_openmp(void) {{
#ifdef _OPENMP
  return 1;
#else
  return 0;
#endif
}}
int tmeasy_lanes_nq(void) {{ return NQ; }}
int tmeasy_lanes_block(void) {{ return B; }}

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

/* The four tires with their Jacobians w.r.t. the inputs the state gives (wheel_jac:
   o and the NJ nonzeros jo of each lane), one per lane. */
TMEASY_CLONES __attribute__((noinline)) static void
lanes_wheels_jac(const double *restrict w, const double *restrict qj, double *restrict o,
                 double *restrict jo) {{
  const int L = 4;
  {wheel_jac}
}}

/* The rest of the linearly implicit trapezoidal step of one vehicle from the four
   lanes of o and jo: the Jacobian by the chain rule, W = I - h/2 J solved by the wheel
   blocks and the Schur complement, xn = x + h W^-1 f (scalar, straight-line). */
TMEASY_CLONES __attribute__((noinline)) static void
lanes_implicit(const double *restrict x, const double *restrict u, const double *restrict o,
               const double *restrict jo, const double *restrict qi, const double *restrict trig,
               double *restrict xn) {{
  const int L = 4, wb = 0;
  {implicit}
}}

/* The linearly implicit trapezoidal step of one vehicle x -> xn (su = cos and sin of
   its steering angle). */
TMEASY_CLONES __attribute__((noinline)) static void
lanes_lintrap1(const double *restrict x, const double *restrict u, const double *restrict su,
               const double *restrict q, double *restrict xn) {{
  double w[NW * 4], g[2], o[NO * 4], jo[NJ * 4], trig[4];
  lanes_sincos(1, x + 2, trig, trig + 1);
  trig[2] = su[0];
  trig[3] = su[1];
  lanes_pre(x, u, q + {q_pre}, trig, w, g, 4, 0);
  lanes_wheels_jac(w, q + {q_wheel_jac}, o, jo);
  lanes_implicit(x, u, o, jo, q + {q_implicit}, trig, xn);
}}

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
  if (scheme == 2) {{
    lanes_lintrap1(x, u, su, q, xn);
    return;
  }}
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

/* One step of one vehicle. */
TMEASY_CLONES
void tmeasy_lanes_euler(const double *restrict x, const double *restrict u,
                        const double *restrict q, double *restrict xn) {{
  double su[2];
  lanes_sincos(1, u, su, su + 1);
  lanes_step(0, 1, x, u, su, q, xn);
}}
TMEASY_CLONES
void tmeasy_lanes_heun(const double *restrict x, const double *restrict u,
                       const double *restrict q, double *restrict xn) {{
  double su[2];
  lanes_sincos(1, u, su, su + 1);
  lanes_step(1, 1, x, u, su, q, xn);
}}
TMEASY_CLONES
void tmeasy_lanes_linear_trapezoidal(const double *restrict x, const double *restrict u,
                                     const double *restrict q, double *restrict xn) {{
  double su[2];
  lanes_sincos(1, u, su, su + 1);
  lanes_step(2, 1, x, u, su, q, xn);
}}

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
LANES_UNIT(lanes_unit_lintrap, 2) /* one vehicle a unit (no blocks, below) */

static void lanes_unit(int scheme, long t, long blocks, long n, long k, double *X,
                       const double *U, const double *q, long q_stride) {{
  if (scheme == 0)
    lanes_unit_euler(t, blocks, n, k, X, U, q, q_stride);
  else if (scheme == 1)
    lanes_unit_heun(t, blocks, n, k, X, U, q, q_stride);
  else
    lanes_unit_lintrap(t, blocks, n, k, X, U, q, q_stride);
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


def lanes_source(tire: TireParameters | TireStructure) -> tuple[str, tuple]:
    """C of the lane kernel (module docstring) and the three hoisted parts."""
    pre, wheel, post, wheel_jac, implicit = parts = _hoisted(tire)
    offsets = list(accumulate((1, *(part.size for part in parts))))
    wheel_c = _part(wheel.prepared, "w", {0: "w", 1: "qw"}, {0: "o"}, "wheel")
    wheel2_c = _part(wheel.prepared, "w", {0: "w", 1: "qw"}, {0: "o"}, "wheel2")
    source = _TEMPLATE.format(
        nx=NX,
        nu=NU,
        nq=offsets[5],
        nw=len(WHEEL_INPUTS),
        no=len(WHEEL_OUTPUTS),
        nj=wheel_jac.prepared.nnz_out(1),
        block=BLOCK,
        q_pre=offsets[0],
        q_wheel=offsets[1],
        q_post=offsets[2],
        q_wheel_jac=offsets[3],
        q_implicit=offsets[4],
        wheel_jac=_part(wheel_jac.prepared, "w", {0: "w", 1: "qj"}, {0: "o", 1: "jo"}, "wheel"),
        implicit=_part(
            implicit.prepared,
            "i",
            {0: "x", 1: "u", 2: "o", 3: "jo", 4: "qi"},
            {0: "xn"},
            "implicit",
        ),
        pre=_part(pre.prepared, "p", {0: "x", 1: "u", 2: "qp"}, {0: "w", 1: "g"}, "pre"),
        wheel_macro=" \\\n  ".join(wheel_c.split("\n  ")),
        wheel2_macro=" \\\n  ".join(wheel2_c.split("\n  ")),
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
    """A loaded lane kernel (:func:`vehicle_lanes`): both schemes of :data:`LANE_SCHEMES`.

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
    """

    path: Path
    openmp: bool
    nq: int
    block: int
    _parts: tuple = field(repr=False)
    _library: object = field(repr=False)

    def prepare(self, road, p_tire, p_vehicle, h: float) -> np.ndarray:
        """q of the road values, the tire and vehicle vectors and the step h [s] (once per run)."""
        if not 0 < float(h) < np.inf:
            raise ParameterError("h", h, "must be a finite number > 0 [s]")
        pre, wheel, post, wheel_jac, implicit = self._parts
        q = np.concatenate([
            [float(h)],
            np.asarray(pre.prepare(road, p_vehicle), dtype=float).ravel(),
            np.asarray(wheel.prepare(p_tire, p_vehicle), dtype=float).ravel(),
            np.asarray(post.prepare(p_vehicle), dtype=float).ravel(),
            np.asarray(wheel_jac.prepare(p_tire, p_vehicle), dtype=float).ravel(),
            np.asarray(implicit.prepare(road, p_vehicle, float(h)), dtype=float).ravel(),
        ])  # fmt: skip
        if q.size != self.nq:
            raise ParameterError("q", q.size, f"the kernel takes {self.nq} values")
        return q

    def step(self, x, u, q, scheme: str = "heun") -> np.ndarray:
        """One step of one vehicle: the 24 states after h (``q`` from :meth:`prepare`)."""
        code = _scheme(scheme)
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
            ``"heun"`` (default) or ``"explicit_euler"``.
        threads : int
            OpenMP threads (taking blocks of vehicles in turn).

        Returns
        -------
        ndarray (24, N): the states after k steps (a new array).
        """
        code = _scheme(scheme)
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
    tire: TireParameters | TireStructure, compiler: str | None = None
) -> VehicleLanes:
    """The lane kernel of ``tire``'s structure (any values of it), from the kernel cache.

    Raises
    ------
    ParameterError
        No C compiler (field ``CC``).
    KernelBuildError
        The compiler failed, or the cache folder cannot be written.
    """
    source, parts = lanes_source(tire)

    def load(path: Path) -> ctypes.CDLL:
        library = ctypes.CDLL(str(path))
        for name in ("tmeasy_lanes_openmp", "tmeasy_lanes_nq", "tmeasy_lanes_block"):
            getattr(library, name).restype = ctypes.c_int
        for name in _STEPS:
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

    what = "the vehicle's lane kernel (explicit Euler, Heun, linearly implicit trapezoidal)"
    library = load_compiled("tmeasy_lanes", source, load, compiler, what=what, level=LEVEL)
    return VehicleLanes(
        path=Path(library._name),
        openmp=bool(library.tmeasy_lanes_openmp()),
        nq=int(library.tmeasy_lanes_nq()),
        block=int(library.tmeasy_lanes_block()),
        _parts=parts,
        _library=library,
    )


_BENCH = """\
/* bench_lanes.c: the lane kernel's single steps [ns per call, best of 60 loops of n/20
   calls] and its batch call [vehicle-steps per second, best of 7] on 1 and 2 threads:
   short loops, many of them, so that the best is one no other work on a shared
   machine interrupted.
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
  for (run = 0; run < 7; ++run) {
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
  printf("tmeasy_lanes_euler_ns %%.6g\\n", 1e9 * per_call(tmeasy_lanes_euler, x, u, n));
  printf("tmeasy_lanes_heun_ns %%.6g\\n", 1e9 * per_call(tmeasy_lanes_heun, x, u, n));
  printf("tmeasy_lanes_linear_trapezoidal_ns %%.6g\\n",
         1e9 * per_call(tmeasy_lanes_linear_trapezoidal, x, u, n));
  for (threads = 1; threads <= 2; ++threads) {
    printf("batch_euler_%%d_per_s %%.6g\\n", threads, rate(0, x, u, vehicles, k, threads));
    printf("batch_heun_%%d_per_s %%.6g\\n", threads, rate(1, x, u, vehicles, k, threads));
  }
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

    Keys ``tmeasy_lanes_euler`` and ``tmeasy_lanes_heun`` [ns per single step,
    the best of 60 loops of ``calls``/20 calls], ``batch_euler_T`` and
    ``batch_heun_T`` [vehicle-steps per second of the batch call, ``vehicles``
    vehicles stepped ``steps`` times, the best of 7 calls, T = 1, 2 threads].
    Built at ``-O3 -fno-math-errno`` with OpenMP where the compiler has it, as
    the cached kernel.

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
    kernel = vehicle_lanes(tire)
    q = kernel.prepare([0.0, 0.0, 1.0, 1.0], tire_vector(tire), vehicle_vector(vehicle), h)
    source, _ = lanes_source(tire)
    out = Path(directory)

    def numbers(values) -> str:
        return ", ".join(repr(float(v)) for v in values)

    with atomic_folder(out) as temp:
        (temp / "lanes.c").write_text(source)
        (temp / "bench_lanes.c").write_text(
            _BENCH % {"q": numbers(q), "x": numbers(x), "u": numbers(u)}
        )
    flags = compilers.optimization_flags(LEVEL)
    done = None
    for extra in ((OPENMP_FLAG,), ()):
        command = [cc, *flags, *extra, "-o", "bench_lanes", "bench_lanes.c", "-lm"]
        done = subprocess.run(command, cwd=out, capture_output=True, text=True)
        if done.returncode == 0:
            break
    if done.returncode != 0:
        raise compilers.BuildError(f"building the lane benchmark failed: {done.stderr.strip()}")
    run = subprocess.run(
        [str(out / "bench_lanes"), str(calls), str(vehicles), str(steps)],
        capture_output=True,
        text=True,
    )
    if run.returncode != 0:
        raise SimulationError(f"the lane benchmark failed: {run.stderr.strip()}")
    values = {}
    for key, value in map(str.split, run.stdout.splitlines()):
        values[key.removesuffix("_ns").removesuffix("_per_s")] = float(value)
    return values
