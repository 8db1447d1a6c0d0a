"""Numpy twins of the compiled env kernels: the path projection against a brute-force
projection onto the exact path, the observation builder against the feature table of
``observation.py`` written out in numpy, the step's bookkeeping against its rules in numpy
(events, progress, ETAs, metrics, rewards)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from uav_coop_env import uav_coop_v0
from uav_coop_env.common.angles import wrap_to_pi_into
from uav_coop_env.geometry._projection_kernel import (
    KIND,
    ROUGH_ATAN2_ERROR_RAD,
    project,
    rough_atan2,
)
from uav_coop_env.geometry.reference_table import ReferenceTable
from uav_coop_env.planning import plan_cooperative
from uav_coop_env.sim.scenarios import paper_starts


def _brute_force(path, point, s_guess, half_window=200.0, step=0.05):
    """Nearest point of the exact path within +-half_window of s_guess: (s, signed cross)."""
    s = np.arange(max(0.0, s_guess - half_window), min(path.length, s_guess + half_window), step)
    x, z, psi, _ = path.sample(s)
    d2 = (x - point[0]) ** 2 + (z - point[1]) ** 2
    k = int(np.argmin(d2))
    rx, rz = point[0] - x[k], point[1] - z[k]
    return s[k], math.cos(psi[k]) * rz - math.sin(psi[k]) * rx


def test_projection_kernel_equals_brute_force_on_the_exact_path():
    plan = plan_cooperative(paper_starts(), (0.0, 0.0), design_wind_mps=5.7)
    paths = list(plan.reference_paths)
    table = ReferenceTable([paths])
    rng = np.random.default_rng(0)
    for _ in range(40):
        s_true = rng.uniform(100.0, [p.length - 100.0 for p in paths])  # (N,)
        offset = rng.uniform(-300.0, 300.0, len(paths))
        pos = np.empty((1, len(paths), 2))
        for i, p in enumerate(paths):
            x, z, psi, _ = p.sample(np.array([s_true[i]]))
            pos[0, i] = (x[0] - offset[i] * math.sin(psi[0]), z[0] + offset[i] * math.cos(psi[0]))
        s_prev = (s_true + rng.uniform(-100.0, 100.0, len(paths)))[None]
        proj = table.project(pos, s_prev)
        for i, p in enumerate(paths):
            s_ref, cross_ref = _brute_force(p, pos[0, i], s_true[i])
            # The table is a polyline of the path, ds = 5 m apart: its chords sit within
            # ds^2 / (8 R) of the arcs, and a foot point on a chord maps to arc length within
            # (ds / 2) |offset| / R (allowed twice that: joints of arcs and lines).
            radius = plan.uavs[i].turn_radius_m
            assert proj.s[0, i] == pytest.approx(
                s_ref, abs=table.ds * abs(offset[i]) / radius + 0.05)
            assert proj.cross[0, i] == pytest.approx(cross_ref, abs=0.05)


def _scan_projection(table, pos, s_prev):
    """``table.project`` by the definition: every sample of the window scanned."""
    p = table.project(pos, s_prev, scan_only=True)
    return p.s, p.cross, p.psi


def _tables_of_every_geometry():
    """Reference tables whose paths have lines, arcs of several radii (down to 150 m, where
    the 1,000 m window holds more than 2.5 rad of arc), the straight extension, and (the
    last table) Dubins paths joined into more runs than the run arrays first hold (8)."""
    from uav_coop_env.geometry.dubins_path import shortest_path
    from uav_coop_env.geometry.reference_path import ReferencePath

    rng = np.random.default_rng(3)
    plan = plan_cooperative(paper_starts(), (0.0, 0.0), design_wind_mps=5.7)
    tables = [ReferenceTable([list(plan.reference_paths)])]
    for radius in (150.0, 600.0, 1200.0, 9000.0):
        paths = []
        for _ in range(4):
            start = (*rng.uniform(-8000.0, 8000.0, 2), rng.uniform(-np.pi, np.pi))
            end = (*rng.uniform(-8000.0, 8000.0, 2), rng.uniform(-np.pi, np.pi))
            paths.append(ReferencePath((shortest_path(start, end, radius),)))
        tables.append(ReferenceTable([paths]))
    joined = []
    for _ in range(4):
        poses = [(*rng.uniform(-6000.0, 6000.0, 2), rng.uniform(-np.pi, np.pi))
                 for _ in range(6)]
        joined.append(ReferencePath(tuple(shortest_path(a, b, 800.0)
                                          for a, b in zip(poses, poses[1:], strict=False))))
    tables.append(ReferenceTable([joined]))
    return tables


def test_projection_by_runs_is_the_full_scan_to_the_bit():
    # The pruned projection must pick the scan's sample for any point: near the paths, far
    # from them, at arc centres (where every sample of the arc is equally far), on the
    # samples themselves, beyond the ends, and not finite.
    rng = np.random.default_rng(11)
    for table in _tables_of_every_geometry():
        starts, records = table.runs
        kinds = records[0][..., KIND]
        assert (kinds[starts[0][:, :-1] < table.n_samples] < 2).all()  # no run scanned
        n = table.lengths.shape[1]
        for trial in range(300):
            s_true = rng.uniform(-500.0, table.lengths[0] + 4000.0)
            x, z, psi = (a[0] for a in table.point(s_true[None]))
            spread = (5.0, 300.0, 3000.0, 30000.0)[trial % 4]
            pos = np.stack([x, z], -1)[None] + rng.normal(0.0, spread, (1, n, 2))
            if trial % 7 == 0:  # at the centres of the arcs the window holds
                kappa = table.curvature(s_true[None])[0]
                bent = kappa != 0
                pos[0, bent, 0] = x[bent] - np.sin(psi[bent]) / kappa[bent]
                pos[0, bent, 1] = z[bent] + np.cos(psi[bent]) / kappa[bent]
            if trial % 11 == 0:  # exactly on a sample
                j = np.clip((s_true / table.ds).astype(int), 0, table.n_samples - 1)
                pos[0, :, 0], pos[0, :, 1] = table.x[0, np.arange(n), j], table.z[
                    0, np.arange(n), j]
            if trial == 13:
                pos[0, 0] = np.nan
                pos[0, 1] = 1e300
            s_prev = (s_true + rng.uniform(-800.0, 800.0, n))[None]
            got = table.project(pos, s_prev)
            want = _scan_projection(table, pos, s_prev)
            for a, b in zip((got.s, got.cross, got.psi), want, strict=True):
                np.testing.assert_array_equal(a, b)


def test_the_projections_prefetch_hint_changes_no_answer():
    # The step hands the projection each UAV's arc length a step earlier, from which it
    # extrapolates where to prefetch: any value there, stale, absurd or not finite, must
    # leave every answer as it is. Several episodes, so the hints run ahead across them.
    rng = np.random.default_rng(5)
    table = _tables_of_every_geometry()[-1]
    table.select(np.zeros(6, dtype=np.intp))
    b, n = table.lengths.shape
    s_prev = rng.uniform(-100.0, table.lengths.max() + 2000.0, (b, n))
    x, z, _ = table.point(s_prev)
    pos = np.stack([x, z], -1) + rng.normal(0.0, 400.0, (b, n, 2))

    def projected(s_earlier):
        out = [np.empty((b, n)) for _ in range(3)]
        project(table.x, table.z, table.psi, *table.runs, table.rows, table.ds, pos, s_prev,
                s_earlier, table._back, table._window, *out, False)
        return out

    want = projected(s_prev)
    np.testing.assert_array_equal(want[0], table.project(pos, s_prev).s)
    for s_earlier in (s_prev - 30.0, np.full((b, n), np.nan), np.full((b, n), -1e300),
                      np.full((b, n), 1e300), rng.uniform(-1e6, 1e6, (b, n))):
        for got, expected in zip(projected(np.ascontiguousarray(s_earlier)), want, strict=True):
            np.testing.assert_array_equal(got, expected)


def test_point_kernel_is_its_numpy_form_to_the_bit():
    # The compiled interpolation against point_numpy on every table geometry, with arc
    # lengths before the start, beyond the end, infinite and on the samples themselves, on
    # a table of several episodes (rows picked out of order); NaN is refused by both.
    rng = np.random.default_rng(12)
    for table in _tables_of_every_geometry():
        n = table.lengths.shape[1]
        table.select(np.zeros(5, dtype=np.intp))  # five episodes on the one stored row
        for trial in range(40):
            s = rng.uniform(-500.0, table.lengths.max() + 4000.0, (5, n))
            if trial % 5 == 0:
                s[0, 0], s[1, -1] = np.inf, -np.inf
            if trial % 3 == 0:
                s[2] = np.round(s[2] / table.ds) * table.ds
            got, want = table.point(s), table.point_numpy(s)
            for a, b in zip(got, want, strict=True):
                np.testing.assert_array_equal(a, b)
        s[3, 0] = np.nan
        with pytest.raises(ValueError, match="must not be NaN"):
            table.point(s)
        with pytest.raises(ValueError, match="must not be NaN"):
            table.point(s[None])  # the numpy path


@njit(cache=True)
def _rough_atan2(y, x):
    """``_reference_kernel.rough_atan2`` (inlined where it is used) as a compiled call."""
    return rough_atan2(y, x)


def test_the_projections_rough_arctangent_is_within_its_bound():
    # Its error against math.atan2 over magnitudes from 1e-3 to 1e5 m, every octant and the
    # axes, within ROUGH_ATAN2_ERROR_RAD (far below a sample's angle, which is what the
    # projection needs); NaN stays NaN.
    rng = np.random.default_rng(13)
    points = rng.normal(size=(100_000, 2)) * 10.0 ** rng.uniform(-3.0, 5.0, (100_000, 1))
    axes = [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (1.0, 1.0), (-1.0, -1.0),
            (0.0, 0.0), (1e-300, -1.0)]
    worst = max(abs(_rough_atan2(y, x) - math.atan2(y, x)) for y, x in [*points, *axes])
    assert worst <= ROUGH_ATAN2_ERROR_RAD < 2e-8
    assert math.isnan(_rough_atan2(math.nan, 1.0)) and math.isnan(_rough_atan2(1.0, math.nan))


def test_a_run_off_its_own_geometry_is_scanned():
    # A run whose samples do not lie on its line (here: one sample moved 1 cm) is scanned
    # whole, and the projection is still the scan's.
    from uav_coop_env.geometry._projection_kernel import SCAN

    table = _tables_of_every_geometry()[0]
    table.z[0, 0, 40] += 0.01
    table._index_runs(0, 0)
    starts, records = (a[0, 0] for a in table.runs)
    run = np.searchsorted(starts, 40, side="right") - 1
    assert records[run, KIND] == SCAN
    pos = np.array([[[table.x[0, 0, 40] + 3.0, table.z[0, 0, 40] - 2.0]] * 4])
    s_prev = np.full((1, 4), 40 * table.ds)
    got = table.project(pos, s_prev)
    for a, b in zip((got.s, got.cross, got.psi), _scan_projection(table, pos, s_prev),
                    strict=True):
        np.testing.assert_array_equal(a, b)


def _numpy_observations(core) -> np.ndarray:
    """``observation.py``'s table, feature by feature, for episode 0."""
    layout = core.layout
    low, high = layout.bounds()
    n, k = core.n, layout.n_neighbors
    psi = core.plant.headings(core.state)[0]
    v = core.plant.airspeeds(core.state)[0]
    v0 = core.limits.nominal_speed_mps
    eta = core.expected_arrival()[0]
    known = core.active[0] | np.isfinite(core.arrival_time[0])
    team = eta[known].mean() if known.any() else eta.mean()
    out = np.zeros((n, layout.size))
    for i in range(n):
        f = {}
        rel = psi[i] - core.proj.psi[0, i]
        to_slot = core.slots[0, i, :2] - core.pos[0, i]
        bearing = math.atan2(to_slot[1], to_slot[0]) - psi[i]
        slot_err = core.slots[0, i, 2] - psi[i]
        length = core.table.lengths[0, i]
        f["speed"] = [v[i] / v0 - 1.0]
        f["heading_to_path"] = [math.sin(rel), math.cos(rel)]
        f["cross_track"] = [core.proj.cross[0, i] / 1000.0]
        f["progress"] = [core.proj.s[0, i] / length]
        f["distance_to_go"] = [(length - core.proj.s[0, i]) / 10000.0]
        f["timing"] = [(eta[i] - team) / 10.0]
        f["slot_bearing"] = [math.sin(bearing), math.cos(bearing)]
        f["slot_range"] = [np.hypot(*to_slot) / 10000.0]
        f["slot_heading_error"] = [math.sin(slot_err), math.cos(slot_err)]
        f["last_action"] = list(core.last_action[0, i])
        f["time"] = [min(core.steps[0] / core.max_cycles, 1.0)]
        others = [j for j in range(n) if j != i and core.active[0, j]]
        others.sort(key=lambda j: (np.hypot(*(core.pos[0, j] - core.pos[0, i])), j))
        c, s = math.cos(psi[i]), math.sin(psi[i])
        for slot in range(k):
            if slot < len(others):
                j = others[slot]
                r = core.pos[0, j] - core.pos[0, i]
                w = core.ground_velocity[0, j] - core.ground_velocity[0, i]
                f[f"neighbour_{slot}_pos"] = [(r[0] * c + r[1] * s) / 5000.0,
                                              (-r[0] * s + r[1] * c) / 5000.0]
                f[f"neighbour_{slot}_vel"] = [(w[0] * c + w[1] * s) / 100.0,
                                              (-w[0] * s + w[1] * c) / 100.0]
                f[f"neighbour_{slot}_present"] = [1.0]
            else:
                f[f"neighbour_{slot}_pos"] = [0.0, 0.0]
                f[f"neighbour_{slot}_vel"] = [0.0, 0.0]
                f[f"neighbour_{slot}_present"] = [0.0]
        out[i] = np.concatenate([f[name] for name in layout.names])
    return np.clip(out, low, high).astype(np.float32)


@pytest.mark.parametrize("n_neighbors", [1, 3, 5])
def test_observation_kernel_equals_the_feature_table(n_neighbors):
    env = uav_coop_v0.parallel_env(scenario="random", plant="point_mass", n_uavs=5,
                                   n_neighbors=n_neighbors, max_cycles=300)
    env.reset(seed=2)
    rng = np.random.default_rng(2)
    for step in range(120):
        obs, *_ = env.step({a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents})
        if step % 20 == 0:
            core = env.unwrapped.core
            got = core.observations()[0]
            np.testing.assert_allclose(got, _numpy_observations(core), atol=2e-6)
    core.proj.cross[0, 0] = 1e6  # a clipped feature stays at its bound in both
    np.testing.assert_allclose(core.observations()[0], _numpy_observations(core), atol=2e-6)
    core.pos[0, 1] = core.slots[0, 1, :2]  # on its slot: bearing 0, as atan2(0, 0)
    got = core.observations()[0]
    assert np.isfinite(got).all()
    np.testing.assert_allclose(got, _numpy_observations(core), atol=2e-6)


def _numpy_point_mass_step(state, command, wind, wind_rate, bias, config, dt):
    """The point-mass module docstring's equations, RK4 in numpy with plain cos/sin."""
    from uav_coop_env.common.atmosphere import GRAVITY_MPS2 as g
    from uav_coop_env.plants.layout import PointMass as L

    lim = config.limits
    v_min, v_max = lim.speed_range_mps
    n_cmd = (1.0 + bias) * np.clip(command[..., 0], -lim.max_overload, lim.max_overload)
    v_cmd = np.clip(command[..., 1], v_min, v_max)
    wr0, wr1 = wind_rate[..., 0], wind_rate[..., 1]

    def deriv(y):
        x, z, v, psi, n = y
        c, s = np.cos(psi), np.sin(psi)
        dv = np.clip(config.speed_gain_per_s * (v_cmd - v), -config.max_deceleration_mps2,
                     config.max_acceleration_mps2) - (wr0 * c + wr1 * s)
        dpsi = (g * n - (-wr0 * s + wr1 * c)) / v
        dn = (n_cmd - n) / config.overload_time_constant_s
        return np.stack([v * c, v * s, dv, dpsi, dn])

    y = np.stack([state[..., L.X], state[..., L.Z], state[..., L.V], state[..., L.PSI_V],
                  state[..., L.N_Z]])
    h = config.internal_dt_s
    steps = int(round(dt / h))
    for _ in range(steps):
        k1 = deriv(y)
        k2 = deriv(y + 0.5 * h * k1)
        k3 = deriv(y + 0.5 * h * k2)
        k4 = deriv(y + h * k3)
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    t = steps * h
    out = state.copy()
    out[..., L.X] = y[0] + wind[..., 0] * t + 0.5 * wr0 * t * t  # the air mass moves too
    out[..., L.Z] = y[1] + wind[..., 1] * t + 0.5 * wr1 * t * t
    out[..., L.V], out[..., L.PSI_V], out[..., L.N_Z] = y[2], y[3], y[4]
    return out


def test_point_mass_kernel_equals_its_equations_in_numpy():
    from uav_coop_env.disturbances import Disturbance
    from uav_coop_env.plants import make_plant

    plant = make_plant("point_mass")
    rng = np.random.default_rng(5)
    b, n = 3, 7
    poses = np.concatenate([rng.uniform(-1e4, 1e4, (b, n, 2)), rng.uniform(-4, 4, (b, n, 1))],
                           axis=-1)
    state = plant.initial_state(poses, speed_mps=rng.uniform(80, 120, (b, n)))
    for _ in range(20):
        command = np.stack([rng.uniform(-1.5, 1.5, (b, n)), rng.uniform(70, 130, (b, n))], -1)
        wind = np.concatenate([rng.uniform(-8, 8, (b, n, 2)), np.zeros((b, n, 1))], -1)
        rate = np.concatenate([rng.uniform(-1, 1, (b, n, 2)), np.zeros((b, n, 1))], -1)
        bias = rng.uniform(0, 0.05, (b, n))
        got = plant.step(state, command, Disturbance(wind, rate, bias), dt=0.5)
        want = _numpy_point_mass_step(state, command, wind, rate, bias, plant.config, 0.5)
        np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-8)
        state = got


def test_point_mass_batch_equals_its_bodies_one_at_a_time_to_the_bit():
    """``step_bodies`` integrates bodies in SIMD chunks with the series turn and redoes a
    body that turned over ``SMALL_TURN_RAD`` alone: every body's state must be
    ``step_one_body``'s, whatever its place in a chunk (150 bodies: two full chunks and a
    part), turning little or much."""
    from uav_coop_env.common.angles import SMALL_TURN_RAD
    from uav_coop_env.plants import make_plant
    from uav_coop_env.plants.layout import PointMass as L
    from uav_coop_env.plants.point_mass import step_bodies, step_one_body

    plant = make_plant("point_mass")
    rng = np.random.default_rng(11)
    m = 150
    state = plant.initial_state(
        np.column_stack([rng.uniform(-1e4, 1e4, (m, 2)), rng.uniform(-4, 4, m)])[None])[0]
    # Far below the envelope's 80 m/s, so that some turn over 0.3 rad within one step.
    state[:, L.V], state[:, L.N_Z] = rng.uniform(14, 40, m), rng.uniform(-1.2, 1.2, m)
    command = np.column_stack([rng.uniform(-1.5, 1.5, m), rng.uniform(10, 45, m)])
    wind = np.column_stack([rng.uniform(-8, 8, (m, 2)), np.zeros(m)])
    rate = np.column_stack([rng.uniform(-1, 1, (m, 2)), np.zeros(m)])
    bias = rng.uniform(0, 0.1, m)
    for n_sub in (1, 2, 4):
        batch, alone = np.empty_like(state), np.empty_like(state)
        step_bodies(state, command, wind, rate, bias, plant._params, n_sub, 0.5, batch)
        for k in range(m):
            step_one_body(state, command, wind, rate, bias, plant._params, n_sub, 0.5, k,
                          alone)
        np.testing.assert_array_equal(batch, alone)
        turned = np.abs(batch[:, L.PSI_V] - state[:, L.PSI_V])
        if n_sub >= 2:  # both cases are there: the exact redo is exercised too
            assert (turned > SMALL_TURN_RAD).any() and (turned < SMALL_TURN_RAD).any()


def _numpy_bookkeeping(core, w):
    """What ``CoopCore._bookkeep`` computes, written out in numpy (``events.detect_events``,
    ``rewards.reward_terms`` and the progress rules of ``core.py``), on copies."""
    from uav_coop_env.sim.events import detect_events
    from uav_coop_env.sim.metrics import heading_errors_of
    from uav_coop_env.sim.rewards import reward_terms

    c, dt = core.config, core.config.dt
    e = detect_events(w.pos0, w.pos1, w.psi0, w.psi1, core.slots, w.flying,
                      c.capture_radius_m, c.collision_distance_m)
    arrival_time, arrival_pose = core.arrival_time.copy(), core.arrival_pose.copy()
    if e.arrival_pose is not None:
        arrival_time = np.where(e.arrived, w.t0[:, None] + e.arrival_tau * dt, arrival_time)
        arrival_pose = np.where(e.arrived[..., None], e.arrival_pose, arrival_pose)
    time_s, steps = w.t0 + dt, core.steps + 1
    truncated = w.flying & ~(e.arrived | e.collided) & (steps >= core.max_cycles)[:, None]
    gv = np.where(w.flying[..., None], (w.pos1 - w.pos0) / dt, core.ground_velocity)
    proj = core.table.project(w.pos1.copy(), core.proj.s)
    past_end = w.flying & ~e.arrived & (proj.s > core.table.lengths + c.capture_radius_m)
    missed = (past_end | truncated) & ~core.miss_counted
    active = w.flying & ~(e.arrived | e.collided) & ~truncated
    to_go = np.maximum(core.table.lengths - proj.s, 0.0)
    eta = time_s[:, None] + to_go / np.maximum(np.linalg.norm(gv, axis=-1), 1.0)
    eta = np.where(np.isfinite(arrival_time), arrival_time, eta)
    known = w.flying | np.isfinite(arrival_time)
    count = known.sum(axis=1)
    total = np.where(known, eta, 0.0).sum(axis=1)
    team = np.where(count > 0, total / np.maximum(count, 1), eta.mean(axis=1))
    heading = heading_errors_of(arrival_pose, core.targets)
    terms = reward_terms(
        c.reward_weights, progress_m=np.where(
            w.flying, np.minimum(proj.s, core.table.lengths)
            - np.minimum(core.proj.s, core.table.lengths), 0.0),
        flown_m=np.linalg.norm(w.pos1 - w.pos0, axis=-1),
        cross_track_m=np.where(w.flying, proj.cross, 0.0),
        timing_s=np.where(w.flying, eta - team[:, None], 0.0),
        overload_change=w.overload_change, nearest_m=e.nearest_m,
        safety_m=c.safety_distance_m, arrived=e.arrived,
        arrival_offset_s=arrival_time - team[:, None],
        heading_error_deg=heading if e.arrived.any() else np.zeros_like(eta),
        collided=e.collided, missed=missed)
    return {"arrived": e.arrived, "collided": e.collided, "truncated": truncated,
            "missed": missed, "active": active, "eta": eta, "team": team,
            "arrival_time": arrival_time, "arrival_pose": arrival_pose, "time_s": time_s,
            "ground_velocity": gv, "s": proj.s, "cross": proj.cross, "path_psi": proj.psi,
            "min_separation": np.minimum(core.min_separation, e.nearest_m.min(axis=1)),
            "max_overload_change": np.maximum(core.max_overload_change,
                                              w.overload_change.max(axis=1)),
            "terms": np.stack(list(terms.values())),
            "rewards": np.sum(list(terms.values()), axis=0),
            "collisions": e.collisions}


@pytest.mark.parametrize(("task", "seeds"), [("paper-v0", (0,)), ("crowded-n8-v0", (6, 8)),
                                             ("crowded-n16-v0", (1,)), ("faults-lost-v0", (3,))])
def test_bookkeeping_kernel_equals_its_rules_in_numpy_to_the_bit(task, seeds):
    """Whole flights of the path follower (residual mode, zero actions) with noise: arrivals,
    collisions (crowded starts), lost UAVs, misses and truncation all pass through."""
    env = uav_coop_v0.parallel_env(task=task, plant="point_mass", action_mode="residual",
                                   max_cycles=700)
    core = env.core
    real = core._bookkeep
    seen = {"arrived": 0, "collided": 0, "steps": 0}

    def checked(w):
        want = _numpy_bookkeeping(core, w)
        logged = [len(log) for log in core._collisions]
        rewards, terms = real(w)
        got = {"arrived": w.arrived, "collided": w.collided, "truncated": w.truncated,
               "missed": w.missed, "active": core.active, "eta": w.eta, "team": w.team,
               "arrival_time": core.arrival_time, "arrival_pose": core.arrival_pose,
               "time_s": core.time_s, "ground_velocity": core.ground_velocity,
               "s": core.proj.s, "cross": core.proj.cross, "path_psi": core.proj.psi,
               "min_separation": core.min_separation,
               "max_overload_change": core.max_overload_change,
               "terms": terms, "rewards": rewards}
        for key, value in got.items():
            np.testing.assert_array_equal(value, want[key], err_msg=key)
        new = [entry for b, log in enumerate(core._collisions) for entry in log[logged[b]:]]
        assert [(i, j, d) for _, i, j, d in new] == [(i, j, d) for _, _, i, j, d in
                                                     want["collisions"]]
        seen["arrived"] += int(w.arrived.sum())
        seen["collided"] += int(w.collided.sum())
        seen["steps"] += 1
        return rewards, terms

    core._bookkeep = checked
    rng = np.random.default_rng(5)
    for seed in seeds:
        env.reset(seed=seed)
        while env.agents:
            env.step({a: rng.normal(0.0, 0.05, 2).clip(-1, 1) for a in env.agents})
    assert seen["arrived"] >= 2 and seen["steps"] > 100
    if task.startswith("crowded"):
        assert seen["collided"] >= 1


@pytest.mark.parametrize("mode", ["absolute", "residual"])
def test_command_kernels_equal_the_numpy_mapping_to_the_bit(mode):
    """``step_commands`` and ``held_commands`` against ``action_mapping.commands_from_actions``
    and the ``np.where`` rule they replace: actions outside [-1, 1], commands beyond the
    limits, agents that left."""
    from uav_coop_env.common.limits import VehicleLimits
    from uav_coop_env.sim._step_kernels import held_commands, step_commands
    from uav_coop_env.sim.actions import commands_from_actions

    limits, scale = VehicleLimits(), (0.3, 0.7)
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1.6, 1.6, (5, 4, 2))
    nominal = np.stack([rng.uniform(-1.5, 1.5, (5, 4)), rng.uniform(70.0, 130.0, (5, 4))], -1)
    clipped_ref = actions.clip(-1.0, 1.0)
    cmd_ref = commands_from_actions(clipped_ref, limits, nominal if mode == "residual" else None,
                                    scale)
    v_min, v_max = limits.speed_range_mps
    clipped, cmd = np.empty_like(actions), np.empty_like(actions)
    step_commands(actions.reshape(-1, 2),
                  nominal.reshape(-1, 2) if mode == "residual" else np.zeros((0, 2)), *scale,
                  limits.max_overload, limits.nominal_speed_mps, v_min, v_max,
                  clipped.reshape(-1, 2), cmd.reshape(-1, 2))
    assert np.array_equal(clipped, clipped_ref) and np.array_equal(cmd, cmd_ref)
    assert (cmd_ref[..., 0] == limits.max_overload).any()  # the limits were reached
    flying = rng.random((5, 4)) < 0.6
    last = rng.uniform(-1.0, 1.0, (5, 4, 2))
    held, change = np.empty_like(cmd), np.empty((5, 4))
    held_commands(flying, cmd, last, held, change)
    held_ref = np.where(flying[..., None], cmd, last)
    assert np.array_equal(held, held_ref)
    assert np.array_equal(change, np.where(flying, np.abs(held_ref[..., 0] - last[..., 0]), 0.0))


@njit(cache=True)
def _wrap_array(angles, out):
    """``angles.wrap_to_pi_into`` (inlined where it is used) as a compiled call."""
    wrap_to_pi_into(angles, out)


def test_absolute_actions_for_commands_equal_numpy_to_the_bit():
    """The inverse of the absolute action mapping (``ParallelEnv.action_for_command``) against
    its numpy definition: stack, clip in float64, cast; beyond the limits, NaN, -0.0, and the
    round trip through ``commands_from_actions`` inside the limits."""
    from uav_coop_env.common.limits import VehicleLimits
    from uav_coop_env.sim.actions import absolute_actions_for_commands, commands_from_actions

    limits = VehicleLimits()
    v0, v_max = limits.nominal_speed_mps, limits.speed_range_mps[1]
    rng = np.random.default_rng(5)
    n_z, speed = rng.uniform(-3, 3, 400), rng.uniform(40.0, 160.0, 400)
    n_z[:5], speed[5:8] = (np.nan, -0.0, 0.0, 1e300, -np.inf), (np.nan, np.inf, v0)
    want = np.clip(np.column_stack([n_z / limits.max_overload, (speed - v0) / (v_max - v0)]),
                   -1.0, 1.0).astype(np.float32)
    got = absolute_actions_for_commands(n_z, speed, limits)
    assert got.dtype == np.float32 and got.shape == (400, 2)
    np.testing.assert_array_equal(got, want)
    assert np.array_equal(np.signbit(got), np.signbit(want))
    inside = rng.uniform(-1, 1, (50, 2))
    back = commands_from_actions(inside, limits)
    np.testing.assert_allclose(absolute_actions_for_commands(back[:, 0], back[:, 1], limits),
                               inside, atol=1e-6)
    with pytest.raises(ValueError, match="n_z and speed_mps"):
        absolute_actions_for_commands(np.zeros(4), np.zeros(3), limits)


def test_compiled_angle_wrap_equals_numpy_to_the_bit():
    """``wrap_scalar_to_pi`` (compiled kernels' wrap, with its shortcut inside one turn) and
    its array form ``wrap_to_pi_into`` against numpy's ``wrap_to_pi``, and
    ``mod_2pi_scalar`` against ``mod_2pi``: the same float, sign of zero included, at the
    edges of the shortcut (+-pi and one ulp inside), far outside it, and at inf and NaN."""
    from uav_coop_env.common.angles import mod_2pi, mod_2pi_scalar, wrap_scalar_to_pi, wrap_to_pi

    rng = np.random.default_rng(0)
    edges = [math.pi, -math.pi, np.nextafter(math.pi, 0.0), np.nextafter(-math.pi, 0.0),
             np.nextafter(math.pi, 4.0), np.nextafter(-math.pi, -4.0), 0.0, -0.0,
             2.0 * math.pi, -2.0 * math.pi, 3.0 * math.pi, 1e300, -1e-300, math.inf,
             -math.inf, math.nan]
    angles = np.concatenate([rng.uniform(-4.0, 4.0, 20_000), rng.uniform(-1e4, 1e4, 2_000),
                             edges])
    with np.errstate(invalid="ignore"):
        expected = wrap_to_pi(angles)
    got = np.array([wrap_scalar_to_pi(float(a)) for a in angles])
    np.testing.assert_array_equal(got, expected)
    assert np.array_equal(np.signbit(got), np.signbit(expected))
    # Its array form (the swarm cost's), on arrays all inside one turn (its first pass
    # alone) and with values outside (both passes)
    inside = rng.uniform(-3.0, 3.0, 1_000)
    for batch in (inside, angles, np.append(inside, 7.0)):
        out = np.full(batch.shape, 99.0)
        _wrap_array(batch, out)
        with np.errstate(invalid="ignore"):
            reference = wrap_to_pi(batch)
        np.testing.assert_array_equal(out, reference)
        assert np.array_equal(np.signbit(out), np.signbit(reference))
    # mod_2pi's scalar twin (the exact Dubins segments' wrap), on the same angles
    with np.errstate(invalid="ignore"):
        expected = mod_2pi(angles)
    got = np.array([mod_2pi_scalar(float(a)) for a in angles])
    np.testing.assert_array_equal(got, expected)
    assert np.array_equal(np.signbit(got), np.signbit(expected))


def test_the_projections_four_sample_tournament_is_the_scans_rule():
    """``_consider`` on the usual four candidates (branch-free) keeps what the scan keeps:
    the first least squared distance, never a NaN, an earlier best on a tie; over every
    pattern of ties, infinities and NaNs among the four, after any best so far."""
    from itertools import product

    from uav_coop_env.geometry._projection_kernel import _consider

    def scan_rule(d, lo, best, best_d):
        for q, value in enumerate(d, start=lo):
            if value < best_d or (value == best_d and q < best):
                best, best_d = q, value
        return best, best_d

    values = (1.0, 4.0, math.inf, math.nan)  # squares of 1, 2, inf, NaN: exact
    lo = 10
    for pattern in product(values, repeat=4):
        # Sample q of a path lies sqrt(d) from the origin, so its squared distance is d.
        tx = np.zeros((1, 1, lo + 4))
        tz = np.zeros((1, 1, lo + 4))
        tx[0, 0, lo:] = np.sqrt(pattern)
        for best, best_d in ((3, math.inf), (3, 4.0), (3, 1.0), (12, 1.0), (3, 0.25)):
            got = _consider(0.0, 0.0, tx, tz, 0, 0, lo, lo + 4, best, best_d)
            want = scan_rule(pattern, lo, best, best_d)
            assert got[0] == want[0], (pattern, best, best_d)
            assert got[1] == want[1] or (got[1] != got[1] and want[1] != want[1])
