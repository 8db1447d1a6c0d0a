"""Seeded disturbances per decision step: constant wind, actuator bias, Dryden turbulence and
1-cosine discrete gusts (the last two beyond the paper, which names stochastic disturbances
as future work, Sec. 5).

Everything random is drawn from the ``numpy.random.Generator`` handed in; same generator
state, same disturbances. Draws iterate over arrays in a fixed order, never over sets.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.angles import heading_vector
from uav_coop_env.common.limits import VehicleLimits
from uav_coop_env.disturbances._wind_kernel import wind_into
from uav_coop_env.disturbances.dryden import (
    SEVERITIES,
    DiscreteFilter,
    discretise,
    dryden_parameters,
)
from uav_coop_env.disturbances.sample import Disturbance


@dataclass(frozen=True)
class GustConfig:
    """Discrete 1-cosine gusts (MIL-F-8785C discrete gust shape, full bump).

    A gust of amplitude A and half-length d (m) flown through at V0 adds
    ``A/2 (1 - cos(2 pi t / T))`` for ``0 <= t <= T = 2 d / V0`` along a random horizontal
    direction. Gusts arrive per UAV as a Poisson process; a new one starts only after the
    previous one has passed.
    """

    rate_per_min: float = 0.0
    """Mean gusts per minute per UAV; 0 switches gusts off."""
    amplitude_mps: tuple[float, float] = (2.0, 6.0)
    """Uniform range of the peak gust speed A, m/s."""
    half_length_m: tuple[float, float] = (50.0, 400.0)
    """Uniform range of the gust half-length d_m, m (MIL-F-8785C scales it with the
    vehicle's response; 50-400 m spans 0.5-4 s at 100 m/s)."""

    def __post_init__(self) -> None:
        if not 0 <= self.rate_per_min <= 60:
            raise ValueError(f"rate_per_min must be in [0, 60]; got {self.rate_per_min}")
        for name in ("amplitude_mps", "half_length_m"):
            low, high = getattr(self, name)
            if not 0 < low <= high:
                raise ValueError(f"{name} must satisfy 0 < low <= high; got {(low, high)}")


@dataclass(frozen=True)
class DisturbanceConfig:
    """What disturbs the flight."""

    wind_speed_mps: float = 0.0
    """Constant wind speed, m/s (Table 2: 5.7 m/s; Sec. 4.1: up to 10 m/s)."""
    wind_direction_deg: float = 0.0
    """Direction the wind blows toward, deg, measured like heading (Table 2: 7.6 deg)."""
    overload_bias_range: tuple[float, float] = (0.0, 0.0)
    """Per-UAV actuator bias b drawn uniformly from this range (Sec. 4.1: 0-5 %)."""
    turbulence: str = "none"
    """Dryden turbulence severity: "none", "light", "moderate" or "severe"."""
    turbulence_altitude_m: float = VehicleLimits.altitude_m
    """Altitude for the MIL-F-8785C intensities and scale lengths, m (the env passes its
    vehicle's)."""
    turbulence_airspeed_mps: float = VehicleLimits.nominal_speed_mps
    """Airspeed at which the frozen turbulence field is flown through, m/s (V0; the env
    passes its vehicle's)."""
    gusts: GustConfig = field(default_factory=GustConfig)

    def __post_init__(self) -> None:
        if not 0 <= self.wind_speed_mps <= 50:
            raise ValueError(f"wind_speed_mps must be in [0, 50]; got {self.wind_speed_mps}")
        if not np.isfinite(self.wind_direction_deg):
            raise ValueError("wind_direction_deg must be finite")
        low, high = self.overload_bias_range
        if not -0.5 <= low <= high <= 0.5:
            raise ValueError(f"overload_bias_range must satisfy -0.5 <= low <= high <= 0.5; "
                             f"got {self.overload_bias_range}")
        if self.turbulence not in ("none",) + SEVERITIES:
            raise ValueError(f"turbulence must be 'none' or one of {SEVERITIES}; "
                             f"got {self.turbulence!r}")
        if not 1 <= self.turbulence_airspeed_mps <= 1000:
            raise ValueError("turbulence_airspeed_mps must be in [1, 1000] m/s")

    @property
    def wind_mps(self) -> NDArray[np.float64]:
        """Constant wind (w_x, w_z), m/s."""
        return heading_vector(self.wind_speed_mps, self.wind_direction_deg)


@lru_cache(maxsize=32)
def turbulence_filters(severity: str, altitude_m: float, airspeed_mps: float, dt: float
                       ) -> tuple[NDArray[np.float64], tuple[DiscreteFilter, ...]]:
    """Intensities ``(3,)`` (m/s) and exact discrete filters of the u, v, w components of
    Dryden turbulence of ``severity`` at an altitude, flown through at an airspeed, stepped
    every ``dt`` s (cached: every episode of a task shares them; the arrays are read only)."""
    params = dryden_parameters(altitude_m, severity)
    filters = tuple(discretise(params.scale_m[k] / airspeed_mps, lateral=k > 0, dt=dt)
                    for k in range(3))
    for filt in filters:
        for array in (filt.ad, filt.chol_q, filt.c, filt.chol_p):
            array.flags.writeable = False
    sigma = np.array(params.sigma_mps)
    sigma.flags.writeable = False
    return sigma, filters


def _uniform(u: NDArray[np.float64], low: float, high: float) -> NDArray[np.float64]:
    """``Generator.uniform(low, high)``'s numbers from its ``random()`` draws ``u``: the same
    operations (``low + (high - low) * u``), so the same bits."""
    return low + (high - low) * u


def gust_draws(rng: np.random.Generator, k: int, rate_per_min: float
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The random numbers of k UAVs' next gusts, in the order they are drawn: the Poisson
    waits before them, s ``(k,)``, then the uniforms of their amplitudes, half-lengths and
    directions ``(3, k)``. Numpy's ``uniform(low, high, k)`` is ``low + (high - low)`` times
    k of ``random()``, so one call of 3 k gives the numbers three calls of k gave (a test
    holds it), in a third of the calls."""
    wait = rng.exponential(60.0 / rate_per_min, k)
    return wait, rng.random(3 * k).reshape(3, k)


def next_gusts_into(start: NDArray[np.float64], duration: NDArray[np.float64],
                    amplitude: NDArray[np.float64], direction: NDArray[np.float64],
                    ended: NDArray[np.bool_], wait: NDArray[np.float64],
                    uniforms: NDArray[np.float64], gusts: GustConfig, airspeed_mps: float
                    ) -> None:
    """Give every UAV whose gust has passed (``ended``, the arrays' shape) its next one, in
    place: it starts ``wait`` after the last ended, with the amplitude, length (flown through
    at ``airspeed_mps``) and direction of ``uniforms`` (``gust_draws``, in ``ended``'s
    order)."""
    start[ended] = (start + duration)[ended] + wait
    amplitude[ended] = _uniform(uniforms[0], *gusts.amplitude_mps)
    duration[ended] = 2.0 * _uniform(uniforms[1], *gusts.half_length_m) / airspeed_mps
    direction[ended] = _uniform(uniforms[2], 0.0, 2.0 * np.pi)


def rows_times(a: NDArray[np.float64], m: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a @ m`` for ``a`` ``(..., n)`` and ``m`` ``(n, k)`` or ``(n,)``, as one 2-D product
    over all of a's rows: each row meets the same products in the same order, so the same
    numbers as numpy's stacked product (``tests/test_disturbances.py`` holds it), which
    loops over the leading axes and at a batch's ``(B, N, n)`` took five times as long."""
    return (a.reshape(-1, a.shape[-1]) @ m).reshape(a.shape[:-1] + m.shape[1:])


def filter_step(state: NDArray[np.float64], filt: DiscreteFilter,
                noise: NDArray[np.float64]) -> NDArray[np.float64]:
    """One step of a Dryden filter: ``(..., n)`` state and ``(..., n)`` standard normals."""
    return rows_times(state, filt.ad.T) + rows_times(noise, filt.chol_q.T)


#: What ``wind_into`` takes for the turbulence or the gusts that are off: no rows.
NO_ROWS = np.zeros((0, 0))
NO_ROWS.flags.writeable = False


def turbulence_outputs(states: list[NDArray[np.float64]],
                       filters: tuple[DiscreteFilter, ...] | list[DiscreteFilter]
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                  NDArray[np.float64]]:
    """The u, v and w filters' outputs ``(B, N)`` (unit intensity) for ``wind_into``, or
    three ``NO_ROWS`` without turbulence."""
    if not filters:
        return NO_ROWS, NO_ROWS, NO_ROWS
    return (rows_times(states[0], filters[0].c), rows_times(states[1], filters[1].c),
            rows_times(states[2], filters[2].c))


class DisturbanceModel:
    """Generates one ``Disturbance`` per decision step for B episodes x N UAVs.

    Turbulence components are laid out in the frame of the mean wind (u along it, v across
    it, w vertical; along +x when there is no wind). MIL-F-8785C defines them in body axes;
    for a vehicle that turns through large angles this only changes which spectrum applies to
    which horizontal axis, not the intensities. UAVs are kilometres apart, far beyond the
    533 m scale length, so each gets an independent realisation.

    Args:
        config: the disturbance settings.
        batch, n_uavs: B and N.
        rng: the episode's generator.
        dt: decision step, s.
        overload_bias: ``(B, N)`` bias to use instead of drawing from the configured range.
    """

    def __init__(self, config: DisturbanceConfig, batch: int, n_uavs: int,
                 rng: np.random.Generator, dt: float = 0.5,
                 overload_bias: NDArray[np.float64] | None = None) -> None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator; got {type(rng).__name__}")
        self.config, self.dt, self._rng = config, float(dt), rng
        self.shape = (batch, n_uavs)
        self.time_s = 0.0
        if overload_bias is None:
            overload_bias = rng.uniform(*config.overload_bias_range, size=self.shape)
        self.overload_bias = np.broadcast_to(np.asarray(overload_bias, float), self.shape).copy()
        self._filters = []
        self._states = []
        if config.turbulence != "none":
            self.sigma_mps, filters = turbulence_filters(
                config.turbulence, config.turbulence_altitude_m,
                config.turbulence_airspeed_mps, self.dt)
            for filt in filters:
                n = filt.ad.shape[0]
                self._filters.append(filt)
                self._states.append(rng.standard_normal(self.shape + (n,)) @ filt.chol_p.T)
        else:
            self.sigma_mps = np.zeros(3)
        a = np.deg2rad(config.wind_direction_deg)
        self.wind_axes = (np.cos(a), np.sin(a))  # (cos, sin) of the mean wind's direction
        # ``wind_into``'s per-episode rows of the mean wind and its axes (the same for every
        # episode of the model), made once rather than every step.
        self._mean_rows = np.tile(np.asarray(config.wind_mps, dtype=float), (batch, 1))
        self._axes_rows = np.tile(np.asarray(self.wind_axes, dtype=float), (batch, 1))
        g = config.gusts
        self._gust_on = g.rate_per_min > 0
        if self._gust_on:  # every UAV's first gust, as if one had just ended at t = 0
            self._gust_start = np.zeros(self.shape)
            self._gust_duration = np.zeros(self.shape)
            self._gust_amp, self._gust_dir = np.zeros(self.shape), np.zeros(self.shape)
            self._next_gusts(np.ones(self.shape, dtype=bool))
        self._current = self._wind_at_now()

    # ------------------------------------------------------------------------------------
    def _wind_at_now(self) -> NDArray[np.float64]:
        """``(B, N, 3)`` wind (w_x, w_z, w_up) at the current time (``wind_into``)."""
        wind = np.empty(self.shape + (3,))
        gusts = ((self._gust_start, self._gust_duration, self._gust_amp, self._gust_dir)
                 if self._gust_on else (NO_ROWS, NO_ROWS, NO_ROWS, NO_ROWS))
        wind_into(wind, self._mean_rows, self._axes_rows, self.sigma_mps,
                  *turbulence_outputs(self._states, self._filters),
                  np.full(self.shape[0], self.time_s), *gusts)
        return wind

    def _advance(self) -> None:
        self.time_s += self.dt
        for k, filt in enumerate(self._filters):
            noise = self._rng.standard_normal(self._states[k].shape)
            self._states[k] = filter_step(self._states[k], filt, noise)
        if self._gust_on:
            ended = self.time_s > self._gust_start + self._gust_duration
            if ended.any():
                self._next_gusts(ended)

    def _next_gusts(self, ended: NDArray[np.bool_]) -> None:
        """Draw the next gust of every UAV whose gust has passed (a Poisson wait after it)."""
        wait, uniforms = gust_draws(self._rng, int(np.count_nonzero(ended)),
                                    self.config.gusts.rate_per_min)
        next_gusts_into(self._gust_start, self._gust_duration, self._gust_amp, self._gust_dir,
                        ended, wait, uniforms, self.config.gusts,
                        self.config.turbulence_airspeed_mps)

    def step(self) -> Disturbance:
        """The disturbance of the next decision step (wind at its start and its rate)."""
        start = self._current
        self._advance()
        self._current = self._wind_at_now()
        return Disturbance(wind_mps=start, wind_rate_mps2=(self._current - start) / self.dt,
                           overload_bias=self.overload_bias)
