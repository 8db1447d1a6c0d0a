"""``EpisodeDisturbances``: the stochastic disturbances of B episodes stepped as one batch.

Each episode owns its generator (so it replays bit for bit whatever it is batched with), and
``DisturbanceModel`` draws from it step by step. Stepping B such models is a Python loop of
B small steps; here the episodes' states live in ``(B, N, ...)`` arrays and one step is a
few array operations over all of them, with the same numbers to the bit:

* **the same draws in the same order.** A model's step draws, from its episode's generator,
  the turbulence filters' standard normals (u, v, w in turn) and then, only when a UAV's gust
  has passed, the next gust (a Poisson wait, amplitude, length, direction). Consecutive
  standard normals of one generator are the same whether drawn one step at a time or many
  steps in one call, so each episode draws the normals of many steps at once into a buffer,
  up to (and including) the first step at which one of its gusts can end; the gust is drawn
  at that step as the model draws it, and the buffer refills after it.
* **the same arithmetic**: the filter step and the wind (``model.py``'s functions and
  ``_wind_kernel.wind_into``) applied to the stacked arrays.

``tests/test_disturbance_batch.py`` holds the winds equal to those of B separate models.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.disturbances._wind_kernel import wind_into
from uav_coop_env.disturbances.model import (
    NO_ROWS,
    DisturbanceModel,
    filter_step,
    gust_draws,
    next_gusts_into,
    turbulence_outputs,
)
from uav_coop_env.disturbances.sample import Disturbance

#: Most decision steps of normals an episode draws ahead: B x this x 5 N float64 (1.3 MB for
#: B = 1024 teams of 4 UAVs).
_AHEAD_STEPS = 32
#: How much sooner than its computed end a gust is taken to end when deciding how far ahead
#: to draw, s: far above the rounding of a clock summed over a flight.
_END_MARGIN_S = 1e-6
#: Which episodes a step is for: all of them (``slice(None)``) or ``(K,)`` indices.
Episodes = slice | NDArray[np.intp]
#: A gust's arrays: the batch's name, the model's.
_GUST_ARRAYS = (("start", "_gust_start"), ("duration", "_gust_duration"), ("amp", "_gust_amp"),
                ("dir", "_gust_dir"))


class EpisodeDisturbances:
    """The disturbances of B episodes x N UAVs (turbulence and gusts), stepped together.

    ``install(e, model)`` hands episode e a freshly built ``DisturbanceModel`` (its initial
    draws made, its generator then read only through this batch); ``step(idx)`` gives the
    next decision step's ``Disturbance`` of episodes ``idx``, as ``model.step()`` of each
    would. Every episode must share the model's turbulence and gust settings (one task); the
    mean wind may differ.

    Args:
        template: a model of the settings shared by every episode (filters, gust rate, dt).
        batch, n_uavs: B and N.
    """

    def __init__(self, template: DisturbanceModel, batch: int, n_uavs: int) -> None:
        self.dt = template.dt
        self._filters = list(template._filters)
        self.sigma_mps = template.sigma_mps
        self._gusts = template.config.gusts
        self._gust_airspeed_mps = template.config.turbulence_airspeed_mps
        self._gust_on = template._gust_on
        b, n = batch, n_uavs
        self.time_s = np.zeros(b)
        self.overload_bias = np.zeros((b, n))
        self._mean_wind = np.zeros((b, 2))
        self._axes = np.zeros((b, 2))  # (cos, sin) of each episode's mean wind direction
        self._states = [np.zeros((b, n, f.ad.shape[0])) for f in self._filters]
        self._gust = {k: np.zeros((b, n)) for k in ("start", "duration", "amp", "dir")}
        self._current = np.zeros((b, n, 3))
        self._models: list[DisturbanceModel | None] = [None] * b
        # Normals drawn ahead: (B, steps, sum of filter orders x N), read at _next_row.
        self._width = sum(f.ad.shape[0] for f in self._filters) * n
        self._ahead = np.zeros((b, _AHEAD_STEPS, self._width))
        self._next_row = np.zeros(b, dtype=np.intp)
        self._rows = np.zeros(b, dtype=np.intp)

    def install(self, episode: int, model: DisturbanceModel) -> None:
        """Take over a fresh model (batch 1, no step taken yet) as episode ``episode``."""
        if model.shape[0] != 1 or model.time_s != 0.0:
            raise ValueError("install takes a fresh single-episode DisturbanceModel")
        e = episode
        self._models[e] = model
        self.time_s[e] = model.time_s
        self.overload_bias[e] = model.overload_bias[0]
        self._mean_wind[e] = model.config.wind_mps
        self._axes[e] = model.wind_axes
        for k, state in enumerate(model._states):
            self._states[k][e] = state[0]
        if self._gust_on:
            # The model's gust arrays become views of the batch's rows, so its state stays
            # the batch's; the batch draws episode e's next gusts from the model's generator
            # by the model's rule (``gust_draws``, ``next_gusts_into``), written once.
            for key, name in _GUST_ARRAYS:
                self._gust[key][e] = getattr(model, name)[0]
                setattr(model, name, self._gust[key][e:e + 1])
        self._current[e] = model._current[0]
        self._next_row[e] = self._rows[e] = 0

    # ------------------------------------------------------------------------------------
    def _draw_ahead(self, episodes: NDArray[np.intp]) -> None:
        """Refill the normals of ``episodes`` (whose buffers are used up): for each, every
        step before the first at which one of its gusts can end, and that step (its normals
        come before its gust draw)."""
        steps = np.full(len(episodes), _AHEAD_STEPS)
        if self._gust_on:
            end = (self._gust["start"][episodes] + self._gust["duration"][episodes]).min(axis=1)
            # The steps k = 0, 1, ... after now end at time_s + (k + 1) dt; those with
            # (k + 1) dt <= end - time_s - margin cannot see a gust end.
            clear = (end - self.time_s[episodes] - _END_MARGIN_S) // self.dt
            steps = np.minimum(steps, np.maximum(clear, 0).astype(np.intp) + 1)
        for e, rows in zip(episodes.tolist(), steps.tolist(), strict=True):
            # Straight into the buffer's rows (C-contiguous): the same normals, in the same
            # order, as a fresh array of that shape.
            self._models[e]._rng.standard_normal(out=self._ahead[e, :rows])  # type: ignore[union-attr]
        self._next_row[episodes], self._rows[episodes] = 0, steps

    def _noise(self, sel: Episodes, rows: NDArray[np.intp]) -> list[NDArray[np.float64]]:
        """This step's normals of the episodes ``sel`` (``rows``: the same as indices),
        split per filter ``(len(rows), N, n_k)``."""
        used_up = rows[self._next_row[sel] >= self._rows[sel]]
        if used_up.size:
            self._draw_ahead(used_up)
        flat = self._ahead[rows, self._next_row[sel]]
        self._next_row[sel] += 1
        parts, at = [], 0
        for state in self._states:
            size = state.shape[1] * state.shape[2]
            parts.append(flat[:, at:at + size].reshape(len(rows), *state.shape[1:]))
            at += size
        return parts

    def _advance(self, sel: Episodes, rows: NDArray[np.intp]) -> None:
        self.time_s[sel] += self.dt
        if self._filters:
            for k, noise in enumerate(self._noise(sel, rows)):
                self._states[k][sel] = filter_step(self._states[k][sel], self._filters[k],
                                                   noise)
        if self._gust_on:
            g = self._gust
            ended = np.zeros(self.time_s.shape + g["start"].shape[1:], dtype=bool)
            ended[sel] = self.time_s[sel, None] > g["start"][sel] + g["duration"][sel]
            counts = np.count_nonzero(ended, axis=1)
            episodes = np.flatnonzero(counts)
            if episodes.size:
                # Each episode's draws from its own generator, as its model draws them
                # (``gust_draws``), in episode order, which is ``ended``'s order; then the
                # gusts of them all at once (``next_gusts_into``, the model's rule).
                waits, uniforms = [], []
                for e, k in zip(episodes.tolist(), counts[episodes].tolist(), strict=True):
                    model = self._models[e]
                    assert model is not None
                    wait, u = gust_draws(model._rng, k, self._gusts.rate_per_min)
                    waits.append(wait)
                    uniforms.append(u)
                next_gusts_into(g["start"], g["duration"], g["amp"], g["dir"], ended,
                                np.concatenate(waits), np.concatenate(uniforms, axis=1),
                                self._gusts, self._gust_airspeed_mps)

    def _wind_at_now(self, sel: Episodes, count: int) -> NDArray[np.float64]:
        """``(count, N, 3)`` wind of the episodes ``sel`` now (``wind_into``, the model's)."""
        wind = np.empty((count,) + self._current.shape[1:])
        g = self._gust
        gusts = ((g["start"][sel], g["duration"][sel], g["amp"][sel], g["dir"][sel])
                 if self._gust_on else (NO_ROWS, NO_ROWS, NO_ROWS, NO_ROWS))
        wind_into(wind, self._mean_wind[sel], self._axes[sel], self.sigma_mps,
                  *turbulence_outputs([s[sel] for s in self._states], self._filters),
                  self.time_s[sel], *gusts)
        return wind

    def step(self, idx: NDArray[np.intp] | None = None) -> Disturbance:
        """The next decision step's disturbance of episodes ``idx`` (default: all), in
        their order: wind at the step's start, its rate, the bias."""
        if idx is None:  # every episode (each step): slices, views instead of copies
            rows = np.arange(len(self.time_s))
            self._advance(slice(None), rows)
            start, now = self._current, self._wind_at_now(slice(None), len(rows))
            self._current = now  # a new array: ``start`` is handed out, never written again
        else:
            rows = np.asarray(idx, dtype=np.intp)
            start = self._current[rows]
            self._advance(rows, rows)
            now = self._wind_at_now(rows, len(rows))
            self._current[rows] = now
        return Disturbance(wind_mps=start, wind_rate_mps2=(now - start) / self.dt,
                           overload_bias=self.overload_bias[rows])
