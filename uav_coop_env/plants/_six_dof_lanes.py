"""The 6-DOF step by RK4 over 8 bodies at once (``SixDofConfig(kernel="lanes")``).

``_six_dof_kernel.step_bodies`` integrates one body at a time with its state in registers;
every derivative evaluation there calls libm eight times for the attitude's cosines and
sines and twice for asin, and a loop with such calls cannot be vectorized. Here the bodies
go in blocks of ``LANES`` (8 doubles: one AVX-512 register; two AVX2 ones): a block's
states, slopes and inputs lie in one scratch vector, one row of ``LANES`` per quantity,
and each RK4 stage is one loop over the block's lanes whose body is the whole derivative
(``_slopes``, inlined once, in a loop over the four stages: inlined into each stage, it
took two minutes to compile), with the transcendental functions taken from
``_sincos_kernel`` and ``_lane_math`` (polynomials within two ulp of libm), so LLVM runs
the 8 lanes in one instruction each. The arithmetic of Eq. (1) is the per-body kernel's
own (``flow_ratios``, ``rigid_body_rates``, ``actuator_terms``, ``bent_alpha``), and so is
the digital autopilot's (``autopilot_commands``), sampled once a substep.

The result is the per-body RK4's to round-off (``tests/test_six_dof_lanes.py``: within
1e-6 m after a minute of hard manoeuvring; ~5e-12 m over the 12 km of
``benchmarks/bench_plants.py``), not to the bit: the polynomials and the order in which
LLVM fuses multiply-adds differ. A block's unused lanes (the last block of a batch that is
not a multiple of ``LANES``) fly a copy of its last body and are dropped.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.np.unsafe.ndarray import to_fixed_tuple

from uav_coop_env.common._sincos_kernel import REDUCTION_LIMIT_RAD
from uav_coop_env.common._sincos_kernel import _reduced_sincos as sin_cos
from uav_coop_env.common.atmosphere import isa_density_jit
from uav_coop_env.plants._lane_math import LANE_FASTMATH, atan_ratio, exp_nonpositive
from uav_coop_env.plants._six_dof_kernel import (
    ALPHA,
    ALT,
    ALT_REF,
    BETA,
    DX,
    DY,
    DZ,
    F_CGV,
    F_CTH,
    F_SGV,
    I_ALIN,
    I_AP_EVERY,
    I_ASTALL,
    I_BANK,
    I_LEVEL,
    I_NMAX,
    I_VMAX,
    I_VMIN,
    N_FLOW,
    N_Z,
    NX,
    PARAM_NAMES,
    PITCH,
    PV,
    ROLL,
    TH,
    YAW,
    G,
    P,
    V,
    actuator_terms,
    autopilot_commands,
    bent_alpha,
    flow_ratios,
    rigid_body_rates,
    step_bodies,
    turn_demand,
)

#: Bodies per block: one 512-bit vector of doubles.
LANES = 8
_N_PARAMS = len(PARAM_NAMES)
#: Angles (rad) above which a block goes to the per-body kernel: ``_sincos_kernel``'s
#: reduction limit less what one decision step can turn.
_ANGLE_LIMIT_RAD = REDUCTION_LIMIT_RAD - 1e3
# Rows of a block's scratch vector (each LANES long): the state, the state a stage is
# evaluated at, that stage's slope, the RK4 sum of the slopes so far, what the stage hands
# the autopilot (``F_*`` order); then the held autopilot output, the wind at the step start
# and its rate, per-body constants of the step, and the path angle's cosine and sine at the
# stage. One vector with every offset a constant: LLVM then proves the loops' stores and
# loads apart, as a loop of 8 iterations gets no runtime alias checks.
R_Y, R_YT, R_K, R_SUM = 0, NX, 2 * NX, 3 * NX
R_FLOW = 4 * NX  # N_FLOW rows
R_U = R_FLOW + N_FLOW  # 4 rows: aileron, rudder, elevator, thrust commands
R_WIND = R_U + 4  # 3 rows
R_WIND_RATE = R_WIND + 3  # 3 rows
(R_RHO, R_CTH0, R_STH0, R_NCMD, R_VCMD, R_BANK, R_NTOT, R_ALT_REF, R_CTH,
 R_STH) = range(R_WIND_RATE + 3, R_WIND_RATE + 13)
N_ROWS = R_WIND_RATE + 13


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH, inline="always")
def _at(row, lane):
    """Index of ``row``'s ``lane`` in a block vector."""
    return row * LANES + lane


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH, inline="always")
def _state_at(s, row, lane):
    """State columns 0 .. NX-1 of ``lane`` from rows ``row`` .., as a tuple (written out:
    a tuple indexed by a loop variable would keep the loops from vectorizing)."""
    return (s[_at(row, lane)], s[_at(row + 1, lane)], s[_at(row + 2, lane)],
            s[_at(row + 3, lane)], s[_at(row + 4, lane)], s[_at(row + 5, lane)],
            s[_at(row + 6, lane)], s[_at(row + 7, lane)], s[_at(row + 8, lane)],
            s[_at(row + 9, lane)], s[_at(row + 10, lane)], s[_at(row + 11, lane)],
            s[_at(row + 12, lane)], s[_at(row + 13, lane)], s[_at(row + 14, lane)],
            s[_at(row + 15, lane)])


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH, inline="always")
def _store_actuator_slopes(s, lane, act):
    """The servos' and throttle's slopes ``act`` (``actuator_terms``) into rows ``R_K``."""
    s[_at(R_K + DX, lane)] = act[0]
    s[_at(R_K + DY, lane)] = act[1]
    s[_at(R_K + DZ, lane)] = act[2]
    s[_at(R_K + P, lane)] = act[3]


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH, inline="always")
def _stage_state(s, step, level):
    """The stage's state ``y + step * k`` (rows ``R_YT``; k: the last stage's slope), y
    itself for ``step`` 0 (so that a slope left by the block before, even a NaN one, never
    reaches this block), and the cosine and sine of its path angle (rows ``R_CTH``,
    ``R_STH``; in level flight the step's own: Eq. (2) holds theta)."""
    for j in range(NX):
        for lane in range(LANES):
            y = s[_at(R_Y + j, lane)]
            s[_at(R_YT + j, lane)] = y if step == 0.0 else y + step * s[_at(R_K + j, lane)]
    for lane in range(LANES):
        if level:
            cth, sth = s[_at(R_CTH0, lane)], s[_at(R_STH0, lane)]
        else:
            cth, sth = sin_cos(s[_at(R_YT + TH, lane)])
        s[_at(R_CTH, lane)] = cth
        s[_at(R_STH, lane)] = sth


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH, inline="always")
def _add_to_sum(s, weight, start):
    """The RK4 sum of slopes: set to the stage's slope (``start``) or ``weight`` times it
    added."""
    for j in range(NX):
        for lane in range(LANES):
            k = s[_at(R_K + j, lane)]
            s[_at(R_SUM + j, lane)] = k if start else s[_at(R_SUM + j, lane)] + weight * k


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH, inline="always")
def _slopes(s, t_at, params):
    """The derivative at every lane's stage state (rows ``R_YT``), the wind ramped to
    ``t_at`` s into the step and the autopilot output held, into rows ``R_K``; and what the
    autopilot reads there into rows ``R_FLOW``. ``params``: the parameters as a tuple, not the
    array: loads from an array the loop might store into (for all LLVM knows) keep it from
    vectorizing. Values are stored one by one: a tuple indexed by a loop variable would keep
    the loop from vectorizing too."""
    p = params
    a_lin, a_stall = p[I_ALIN], p[I_ASTALL]
    for lane in range(LANES):
        y = _state_at(s, R_YT, lane)
        rate = (s[_at(R_WIND_RATE, lane)], s[_at(R_WIND_RATE + 1, lane)],
                s[_at(R_WIND_RATE + 2, lane)])
        wind = (s[_at(R_WIND, lane)] + rate[0] * t_at,
                s[_at(R_WIND + 1, lane)] + rate[1] * t_at,
                s[_at(R_WIND + 2, lane)] + rate[2] * t_at)
        cth, sth = s[_at(R_CTH, lane)], s[_at(R_STH, lane)]
        cpv, spv = sin_cos(y[PV])
        cp, sp = sin_cos(y[PITCH])
        cg, sg = sin_cos(y[ROLL])
        cd, sd = sin_cos(y[YAW] - y[PV])
        sa, ca, sb, cb, sgv, cgv = flow_ratios(cth, sth, cp, sp, cg, sg, cd, sd)
        alpha, beta = atan_ratio(sa, ca), atan_ratio(sb, cb)  # asin, as ca, cb >= 0
        excess = abs(alpha) - a_lin
        eff_alpha = alpha if excess <= 0.0 else bent_alpha(
            alpha, a_lin, a_stall, exp_nonpositive(-excess / (a_stall - a_lin)))
        rates, qs, drag = rigid_body_rates(y, wind, rate, s[_at(R_RHO, lane)], p, cth, sth,
                                           (cpv, spv, cp, sp, cg, sg, cd, sd), alpha,
                                           eff_alpha, beta, sa, ca, sb, cb, sgv, cgv)
        s[_at(R_K + 0, lane)] = rates[0]
        s[_at(R_K + 1, lane)] = rates[1]
        s[_at(R_K + 2, lane)] = rates[2]
        s[_at(R_K + 3, lane)] = rates[3]
        s[_at(R_K + 4, lane)] = rates[4]
        s[_at(R_K + 5, lane)] = rates[5]
        s[_at(R_K + 6, lane)] = rates[6]
        s[_at(R_K + 7, lane)] = rates[7]
        s[_at(R_K + 8, lane)] = rates[8]
        s[_at(R_K + 9, lane)] = rates[9]
        s[_at(R_K + 10, lane)] = rates[10]
        s[_at(R_K + 11, lane)] = rates[11]
        u = (s[_at(R_U, lane)], s[_at(R_U + 1, lane)], s[_at(R_U + 2, lane)],
             s[_at(R_U + 3, lane)])
        _store_actuator_slopes(s, lane, actuator_terms(y, u, p))
        s[_at(R_FLOW + 0, lane)] = alpha
        s[_at(R_FLOW + 1, lane)] = beta
        s[_at(R_FLOW + 2, lane)] = sa
        s[_at(R_FLOW + 3, lane)] = ca
        s[_at(R_FLOW + 4, lane)] = cb
        s[_at(R_FLOW + 5, lane)] = sgv
        s[_at(R_FLOW + 6, lane)] = cgv
        s[_at(R_FLOW + 7, lane)] = cth
        s[_at(R_FLOW + 8, lane)] = sth
        s[_at(R_FLOW + 9, lane)] = cp
        s[_at(R_FLOW + 10, lane)] = sp
        s[_at(R_FLOW + 11, lane)] = cg
        s[_at(R_FLOW + 12, lane)] = sg
        s[_at(R_FLOW + 13, lane)] = qs
        s[_at(R_FLOW + 14, lane)] = drag


#: ``_slopes`` compiled on its own, for the evaluation at the end of each decision step.
_slopes_once = njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH)(_slopes.py_func)


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH, inline="always")
def _sample_autopilot(s, params, level):
    """The per-body kernel's control law (``autopilot_commands``) for each lane, at the
    state and the flow of the first stage just evaluated (rows ``R_Y``, ``R_FLOW``), its
    output held in rows ``R_U``, and that stage's actuator slopes made under it. ``level``
    is a literal: in level flight the loop vectorizes; in the full mode the altitude hold's
    bank (``turn_demand``, libm's atan2) keeps it lane by lane."""
    for lane in range(LANES):
        y = _state_at(s, R_Y, lane) + (s[_at(R_ALT_REF, lane)],)  # ALT_REF: column 16
        flow = (s[_at(R_FLOW, lane)], s[_at(R_FLOW + 1, lane)], s[_at(R_FLOW + 2, lane)],
                s[_at(R_FLOW + 3, lane)], s[_at(R_FLOW + 4, lane)], s[_at(R_FLOW + 5, lane)],
                s[_at(R_FLOW + 6, lane)], s[_at(R_FLOW + 7, lane)], s[_at(R_FLOW + 8, lane)],
                s[_at(R_FLOW + 9, lane)], s[_at(R_FLOW + 10, lane)],
                s[_at(R_FLOW + 11, lane)], s[_at(R_FLOW + 12, lane)],
                s[_at(R_FLOW + 13, lane)], s[_at(R_FLOW + 14, lane)])
        u = autopilot_commands(y, flow, s[_at(R_NCMD, lane)], s[_at(R_VCMD, lane)], params,
                               level, s[_at(R_BANK, lane)], s[_at(R_NTOT, lane)],
                               atan_ratio(flow[F_SGV], flow[F_CGV]))  # cos gamma_V >= 0
        s[_at(R_U, lane)] = u[0]
        s[_at(R_U + 1, lane)] = u[1]
        s[_at(R_U + 2, lane)] = u[2]
        s[_at(R_U + 3, lane)] = u[3]
        _store_actuator_slopes(s, lane, actuator_terms(y, u, params))


@njit(cache=True, error_model="numpy", inline="always")
def _beyond_reduction(state, first, used):
    """Whether a body of the block has an angle the step could take past
    ``REDUCTION_LIMIT_RAD`` (or one that is not finite)."""
    for m in range(first, first + used):
        for col in (TH, PV, PITCH, YAW, ROLL):
            if not abs(state[m, col]) <= _ANGLE_LIMIT_RAD:
                return True
    return False


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH)
def step_bodies_lanes(state, command, wind, wind_rate, bias, p, n_sub, h, out):
    """``_six_dof_kernel.step_bodies`` by RK4 (whatever ``p``'s integrator code), ``LANES``
    bodies at a time: the same arguments (``(M, NS)`` states, ``(M, 2)`` commands, ``(M, 3)``
    wind and wind rate, ``(M,)`` bias, the parameter vector, ``n_sub`` substeps of ``h`` s,
    ``out``) and the same outputs to round-off. A block with an angle beyond what the
    sine's reduction takes (``_ANGLE_LIMIT_RAD``: ~16,000 turns) is stepped by the per-body
    kernel instead."""
    params = to_fixed_tuple(p, _N_PARAMS)
    level = p[I_LEVEL] > 0.5
    autopilot_every = int(p[I_AP_EVERY])
    s = np.zeros(N_ROWS * LANES)
    for first in range(0, state.shape[0], LANES):
        used = min(LANES, state.shape[0] - first)
        if _beyond_reduction(state, first, used):
            step_bodies(state[first:first + used], command[first:first + used],
                        wind[first:first + used], wind_rate[first:first + used],
                        bias[first:first + used], p, n_sub, h, out[first:first + used])
            continue
        for lane in range(LANES):
            m = first + min(lane, used - 1)  # unused lanes fly a copy of the last body
            for j in range(NX):
                s[_at(R_Y + j, lane)] = state[m, j]
            for j in range(3):
                s[_at(R_WIND + j, lane)] = wind[m, j]
                s[_at(R_WIND_RATE + j, lane)] = wind_rate[m, j]
            # Table 2 limits on the command, then the actuator bias of Sec. 4.1 (as in
            # step_bodies, with its libm calls: once a step, not once a stage).
            n_cmd = min(p[I_NMAX], max(-p[I_NMAX], command[m, 0])) * (1.0 + bias[m])
            s[_at(R_NCMD, lane)] = n_cmd
            s[_at(R_VCMD, lane)] = min(p[I_VMAX], max(p[I_VMIN], command[m, 1]))
            s[_at(R_RHO, lane)] = isa_density_jit(state[m, ALT])
            s[_at(R_CTH0, lane)] = math.cos(state[m, TH])
            s[_at(R_STH0, lane)] = math.sin(state[m, TH])
            s[_at(R_BANK, lane)], s[_at(R_NTOT, lane)] = turn_demand(n_cmd, 1.0, p[I_BANK])
            s[_at(R_ALT_REF, lane)] = state[m, ALT_REF]
        t = 0.0
        for i in range(n_sub):
            # The four RK4 stages in one loop, so that the derivative is compiled (inlined)
            # once, not four times.
            for stage in range(4):
                step = (0.0, 0.5 * h, 0.5 * h, h)[stage]
                _stage_state(s, step, level)
                _slopes(s, t + step, params)
                if stage == 0 and i % autopilot_every == 0:
                    if level:
                        _sample_autopilot(s, params, True)
                    else:
                        _sample_autopilot(s, params, False)
                if stage < 3:
                    _add_to_sum(s, (1.0, 2.0, 2.0)[stage], stage == 0)
            sixth = h / 6.0
            for j in range(NX):
                for lane in range(LANES):
                    s[_at(R_Y + j, lane)] += sixth * (s[_at(R_SUM + j, lane)]
                                                      + s[_at(R_K + j, lane)])
            t += h
        # Outputs: executed overload and flow angles at the end of the step.
        _stage_state(s, 0.0, level)
        _slopes_once(s, t, params)
        for lane in range(used):
            m = first + lane
            for j in range(NX):
                out[m, j] = s[_at(R_Y + j, lane)]
            out[m, ALT_REF] = state[m, ALT_REF]
            out[m, N_Z] = (s[_at(R_Y + V, lane)] * s[_at(R_FLOW + F_CTH, lane)]
                           * s[_at(R_K + PV, lane)] / G)
            out[m, ALPHA] = s[_at(R_FLOW, lane)]
            out[m, BETA] = s[_at(R_FLOW + 1, lane)]
