"""Shared check of configuration mappings: unknown keys are errors, never silently ignored."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any


def reject_unknown(cls: Any, keys: Iterable[str], what: str) -> None:
    """Raise ValueError naming the keys that are not fields of dataclass ``cls``.

    Args:
        cls: a dataclass type.
        keys: the keys given.
        what: how to name one key in the message ("keyword", "TrainConfig field", ...).
    """
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(keys) - known)
    if unknown:
        raise ValueError(f"unknown {what}(s) {unknown}; allowed: {sorted(known)}")
