"""The ``prefetch`` hint compiles for any array and index tuple, leaves data as it was, and
refuses an index of the wrong length or type at compile time."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from uav_coop_env.common._prefetch import prefetch


@njit
def _hint_every_element_then_sum(a):
    total = 0.0
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            for k in range(a.shape[2]):
                prefetch(a, (i, j, k))
                total += a[i, j, k]
    return total


@njit
def _hint_4d(a, i):
    prefetch(a, (i, 0, 0, 0))
    return a[i, 0, 0, 0]


def test_prefetch_changes_nothing():
    a = np.arange(60.0).reshape(3, 4, 5)
    before = a.copy()
    assert _hint_every_element_then_sum(a) == before.sum()
    np.testing.assert_array_equal(a, before)
    assert _hint_every_element_then_sum(a[:, ::2, 1:]) == before[:, ::2, 1:].sum()  # strided
    g = np.arange(48.0).reshape(2, 3, 2, 4)
    assert _hint_4d(g, np.int8(1)) == g[1, 0, 0, 0]


def test_prefetch_refuses_a_wrong_index():
    @njit
    def short(a):
        prefetch(a, (0, 0))

    @njit
    def floats(a):
        prefetch(a, (0, 0, 0.5))

    for bad in (short, floats):
        with pytest.raises(TypingError):
            bad(np.zeros((2, 2, 2)))
