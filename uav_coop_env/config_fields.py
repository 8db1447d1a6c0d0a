"""Shared checks of configurations: unknown keys are errors, never silently ignored, and
fields that must be positive say so by name."""

from __future__ import annotations

import dataclasses
import math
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


def require_positive(config: Any, names: Iterable[str] | None = None) -> None:
    """Raise ValueError naming the first of ``names`` (default: every field) of dataclass
    instance ``config`` that is not a finite number > 0."""
    fields = [f.name for f in dataclasses.fields(config)] if names is None else list(names)
    for name in fields:
        value = getattr(config, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"{type(config).__name__}.{name} must be finite and > 0; "
                             f"got {value!r}")
