"""What each agent knows of its teammates: messages that arrive late and may be lost
(``EnvConfig.comms_delay_steps``, ``comms_drop_prob``; the ``comms`` task).

Every decision step each UAV broadcasts its position, ground velocity, expected arrival
time (its arrival time once arrived) and whether it flies. Agent i's observation at step t
uses, for teammate j, the message j sent at step t - k (k = ``comms_delay_steps``), if that
message reached i: each (receiver, sender) link drops its message with probability p
(``comms_drop_prob``), independently per step. A teammate whose message did not arrive is
absent from the observation (its neighbour block masked, as for a teammate that does not
exist) and from i's team mean ETA: a stale value is never passed off as fresh. With k = 0
and p = 0 every agent sees every teammate as it is now: the environment without comms.

Before the first step, every UAV is taken to have broadcast its initial state all along (a
k-step history of the start). Drops are drawn from the episode's own generator, once per
step, so a seed replays them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

# Fields of a message, in the history array's last axis.
_X, _Z, _VX, _VZ, _ETA, _FLYING, _KNOWN = range(7)
MESSAGE_SIZE = 7


class TeamComms:
    """Delayed, lossy links between the N UAVs of B episodes.

    Args:
        batch: B.
        n_uavs: N.
        delay_steps: k, decision steps a message takes.
        drop_prob: p, probability a message is lost on one link.
    """

    def __init__(self, batch: int, n_uavs: int, delay_steps: int, drop_prob: float) -> None:
        self.delay, self.drop_prob = int(delay_steps), float(drop_prob)
        # Ring buffer of the last k + 1 broadcasts; ``_newest`` indexes the latest.
        self._history = np.zeros((self.delay + 1, batch, n_uavs, MESSAGE_SIZE))
        self._newest = 0
        self._others = ~np.eye(n_uavs, dtype=bool)
        #: ``(B, N, N)``: receiver i got sender j's message this step (never itself).
        self.link = np.broadcast_to(self._others, (batch, n_uavs, n_uavs)).copy()

    @staticmethod
    def _message(pos: NDArray[np.float64], vel: NDArray[np.float64], eta: NDArray[np.float64],
                 flying: NDArray[np.bool_], known: NDArray[np.bool_]) -> NDArray[np.float64]:
        return np.concatenate([pos, vel, eta[..., None], flying[..., None].astype(float),
                               known[..., None].astype(float)], axis=-1)

    def start(self, episodes: NDArray[np.intp], pos: NDArray[np.float64],
              vel: NDArray[np.float64], eta: NDArray[np.float64], flying: NDArray[np.bool_],
              known: NDArray[np.bool_], rngs: list[np.random.Generator]) -> None:
        """New episodes ``episodes``: their whole history is the start (arrays ``(len, N,
        ...)``, one generator each), and their first links are drawn."""
        self._history[:, episodes] = self._message(pos, vel, eta, flying, known)[None]
        self._draw_links(episodes, rngs)

    def broadcast(self, pos: NDArray[np.float64], vel: NDArray[np.float64],
                  eta: NDArray[np.float64], flying: NDArray[np.bool_],
                  known: NDArray[np.bool_], rngs: list[np.random.Generator]) -> None:
        """The messages of this step from every UAV of every episode (``(B, N, ...)``), and
        this step's links (one generator per episode).

        Args:
            pos: ``(B, N, 2)`` positions, m.
            vel: ``(B, N, 2)`` ground velocities, m/s.
            eta: ``(B, N)`` expected arrival (arrival time once arrived), s.
            flying: ``(B, N)`` still flying.
            known: ``(B, N)`` flying or arrived (its ETA counts in a team mean).
            rngs: the episodes' event generators.
        """
        self._newest = (self._newest + 1) % (self.delay + 1)
        self._history[self._newest] = self._message(pos, vel, eta, flying, known)
        self._draw_links(np.arange(len(rngs)), rngs)

    def _draw_links(self, episodes: NDArray[np.intp], rngs: list[np.random.Generator]) -> None:
        if self.drop_prob <= 0.0:
            return
        n = self._others.shape[0]
        for e, rng in zip(episodes.tolist(), rngs, strict=True):
            self.link[e] = (rng.random((n, n)) >= self.drop_prob) & self._others

    def received(self, sel: slice | NDArray[np.intp]) -> tuple[
            NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_],
            NDArray[np.bool_], NDArray[np.bool_]]:
        """What the agents of episodes ``sel`` know of their teammates now.

        Returns:
            ``(pos, vel, eta, flying, known)`` of the messages k steps old (``(rows, N,
            ...)``), and ``link`` ``(rows, N, N)``: receiver i has sender j's.
        """
        old = self._history[(self._newest + 1) % (self.delay + 1)][sel]
        return (np.ascontiguousarray(old[..., _X:_Z + 1]),
                np.ascontiguousarray(old[..., _VX:_VZ + 1]), old[..., _ETA],
                old[..., _FLYING] > 0.5, old[..., _KNOWN] > 0.5,
                np.ascontiguousarray(self.link[sel]))


def received_team_mean(own_eta: NDArray[np.float64], msg_eta: NDArray[np.float64],
                       msg_known: NDArray[np.bool_], link: NDArray[np.bool_]
                       ) -> NDArray[np.float64]:
    """``(rows, N)``: each receiver's team mean ETA over itself and the teammates whose
    message it has (and whose ETA counts: flying or arrived when they sent it).

    Args:
        own_eta: ``(rows, N)`` each agent's own ETA now, s.
        msg_eta: ``(rows, N)`` the ETAs in the messages, s.
        msg_known: ``(rows, N)`` those ETAs count.
        link: ``(rows, N, N)`` receiver i has sender j's message.
    """
    use = link & msg_known[:, None, :]
    total = own_eta + np.where(use, msg_eta[:, None, :], 0.0).sum(axis=2)
    return total / (1.0 + use.sum(axis=2))
