"""The compiled path sampler (``_path_kernel.py``) against the numpy formula it replaced:
the same samples to the bit, for arcs, lines, zero-length segments and arc lengths before
the start and past the end."""

from __future__ import annotations

import numpy as np
import pytest

from uav_coop_env.geometry.dubins import WORDS
from uav_coop_env.geometry.dubins_path import DubinsPath, advance_pose


def _numpy_advance(x, z, psi, length, curvature):
    x, z, psi, length, curvature = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (x, z, psi, length, curvature)))
    psi_end = psi + curvature * length
    straight = curvature == 0.0
    safe_k = np.where(straight, 1.0, curvature)
    x_arc = x + (np.sin(psi_end) - np.sin(psi)) / safe_k
    z_arc = z - (np.cos(psi_end) - np.cos(psi)) / safe_k
    return (np.where(straight, x + length * np.cos(psi), x_arc),
            np.where(straight, z + length * np.sin(psi), z_arc), psi_end)


def _numpy_sample(path: DubinsPath, s):
    starts = np.empty((4, 3))
    starts[0] = path.start
    for k, (ell, kappa) in enumerate(zip(path.segment_lengths, path.curvatures, strict=True)):
        starts[k + 1] = np.array(_numpy_advance(*starts[k], ell, kappa)).ravel()
    bounds = np.cumsum((0.0,) + tuple(path.segment_lengths))
    seg = np.clip(np.searchsorted(bounds, s, side="right") - 1, 0, 2)
    kappa = np.asarray(path.curvatures)[seg]
    local = s - bounds[seg]
    before, after = s < 0.0, s > bounds[-1]
    origin = np.where(after[..., None], starts[3], starts[seg])
    local = np.where(after, s - bounds[-1], local)
    kappa = np.where(before | after, 0.0, kappa)
    x, z, psi = _numpy_advance(origin[..., 0], origin[..., 1], origin[..., 2], local, kappa)
    return starts, (x, z, psi, kappa)


def test_advance_pose_equals_the_numpy_formula_to_the_bit():
    rng = np.random.default_rng(0)
    x, z = rng.uniform(-3e4, 3e4, (2, 500, 1))
    psi = rng.uniform(-10.0, 10.0, (500, 1))
    length = rng.uniform(-100.0, 5000.0, (1, 7))
    curvature = np.array([0.0, 1e-3, -1e-3, 1 / 1200.0, -1 / 1019.0, 0.0, 5e-2])
    for got, want in zip(advance_pose(x, z, psi, length, curvature),
                         _numpy_advance(x, z, psi, length, curvature), strict=True):
        assert got.shape == (500, 7)
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("word", WORDS)
def test_dubins_sampling_equals_the_numpy_formula_to_the_bit(word):
    rng = np.random.default_rng(WORDS.index(word))
    for trial in range(20):
        lengths = rng.uniform(0.0, 4000.0, 3)
        if trial % 4 == 0:
            lengths[rng.integers(3)] = 0.0  # a zero-length segment: two equal bounds
        path = DubinsPath(word, tuple(float(v) for v in lengths), float(rng.uniform(500, 3000)),
                          tuple(float(v) for v in rng.uniform(-2e4, 2e4, 3)))
        s = np.concatenate([rng.uniform(-500.0, path.length + 3000.0, 400),
                            np.cumsum((0.0,) + tuple(path.segment_lengths)),
                            5.0 * np.arange(int(path.length // 5) + 2)])
        starts, want = _numpy_sample(path, s)
        np.testing.assert_array_equal(path.segment_starts, starts)
        for got, ref in zip(path.sample(s), want, strict=True):
            np.testing.assert_array_equal(got, ref)
        one_by_one = np.array([path.pose_at(float(v)) for v in s[:404]])  # random and bounds
        np.testing.assert_array_equal(one_by_one, np.column_stack(want)[:404])
        assert path.end == tuple(float(v) for v in one_by_one[-1, :3])  # the last bound
        grid = s[:50].reshape(5, 10)  # any shape in, that shape out
        assert all(a.shape == (5, 10) for a in path.sample(grid))
    with pytest.raises(ValueError, match="finite"):
        path.pose_at(float("nan"))


@pytest.mark.parametrize("n_segments", [1, 2, 3])
def test_grid_sampling_of_a_reference_path_equals_its_sample_to_the_bit(n_segments):
    """``ReferencePath.sample_grid`` (the reset's compiled pass over the table's grid)
    against ``ReferencePath.sample`` on the same grid: chains of Dubins paths joined end to
    end, zero-length pieces and whole zero-length paths among them, a start heading stored
    wrapped (so a heading offset), and a grid running past the end."""
    from uav_coop_env.geometry.reference_path import ReferencePath

    rng = np.random.default_rng(n_segments)
    for trial in range(12):
        segments, start = [], tuple(float(v) for v in rng.uniform(-2e4, 2e4, 3))
        for k in range(n_segments):
            lengths = rng.uniform(0.0, 3000.0, 3)
            if trial % 3 == 0:
                lengths[rng.integers(3)] = 0.0
            if trial == 6 and k == 0 and n_segments > 1:
                lengths[:] = 0.0  # a path of zero length: its joint is its successor's
            seg = DubinsPath(WORDS[rng.integers(len(WORDS))], tuple(float(v) for v in lengths),
                             float(rng.uniform(500, 3000)), start)
            segments.append(seg)
            x, z, psi = seg.end
            start = (x, z, psi - 2.0 * np.pi * rng.integers(-1, 2))  # stored wrapped, maybe
        path = ReferencePath(tuple(segments))
        ds = float(rng.choice([5.0, 2.5, 7.3]))
        k = int((path.length + 3000.0) / ds) + 1
        out = np.empty((k, 6))[:, 1:5]  # a strided view, as well as a table row
        path.sample_grid(ds, out)
        for c, want in enumerate(path.sample(ds * np.arange(k))):
            np.testing.assert_array_equal(out[:, c], want)
