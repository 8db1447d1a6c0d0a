"""Shared checks of configurations: unknown keys are errors, never silently ignored, and
fields that must be positive say so by name."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from typing import Any

import numpy as np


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


def check_range(name: str, value: float, low: float, high: float,
                low_open: bool = False) -> None:
    """Raise ValueError naming ``name`` unless ``value`` is in ``[low, high]`` (or
    ``(low, high]`` when ``low_open``)."""
    inside = (low < value if low_open else low <= value) and value <= high
    if not inside:
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} must be in {bracket}{low}, {high}]; got {value}")


#: Field metadata key: the name of the switch (a bool field of the same dataclass) without
#: which the field has no effect. A task's digest leaves such a field out while its switch
#: is off (``tasks.task_fields``), so adding an option that acts only when switched on does
#: not change the tasks that leave it off.
ACTS_ONLY_WITH = "acts_only_with"

#: Field metadata key (True): a field added after tasks were frozen, whose default keeps
#: what those tasks did. A task's digest leaves it out while it holds its default
#: (``tasks.task_fields``), so the tasks keep their digests; a task that sets it sees it.
OMIT_AT_DEFAULT = "omit_at_default"


def bounded(default: Any, low: float, high: float, *, integer: bool = False,
            low_open: bool = False, acts_only_with: str | None = None,
            omit_at_default: bool = False) -> Any:
    """A dataclass field whose allowed range is declared with it: ``[low, high]`` (or
    ``(low, high]``), an int when ``integer``; ``check_declared`` enforces it.
    ``acts_only_with``: see ``ACTS_ONLY_WITH``; ``omit_at_default``: ``OMIT_AT_DEFAULT``."""
    metadata: dict[str, Any] = {"range": (low, high), "integer": integer, "low_open": low_open}
    if acts_only_with is not None:
        metadata[ACTS_ONLY_WITH] = acts_only_with
    if omit_at_default:
        metadata[OMIT_AT_DEFAULT] = True
    return dataclasses.field(default=default, metadata=metadata)


def one_of(default: Any, choices: tuple[Any, ...], *, optional: bool = False,
           omit_at_default: bool = False) -> Any:
    """A dataclass field whose allowed values are declared with it (None too if
    ``optional``); ``check_declared`` enforces it. ``omit_at_default``: see
    ``OMIT_AT_DEFAULT``."""
    metadata: dict[str, Any] = {"choices": choices, "optional": optional}
    if omit_at_default:
        metadata[OMIT_AT_DEFAULT] = True
    return dataclasses.field(default=default, metadata=metadata)


def check_declared(config: Any) -> None:
    """Check every field of dataclass instance ``config`` declared with ``bounded`` or
    ``one_of``; raise ValueError naming the field and what it allows."""
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if "choices" in f.metadata:
            choices = f.metadata["choices"]
            if not (value is None and f.metadata["optional"]) and value not in choices:
                allowed = f"None or one of {choices}" if f.metadata["optional"] else \
                    f"one of {choices}"
                raise ValueError(f"{f.name} must be {allowed}; got {value!r}")
        elif "range" in f.metadata:
            low, high = f.metadata["range"]
            bracket = "(" if f.metadata["low_open"] else "["
            if f.metadata["integer"]:
                if not isinstance(value, int) or isinstance(value, bool):
                    raise ValueError(f"{f.name} must be an int in {bracket}{low}, {high}]; "
                                     f"got {value!r}")
            elif isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{f.name} must be a number in {bracket}{low}, {high}]; "
                                 f"got {value!r}")
            check_range(f.name, value, low, high, f.metadata["low_open"])


def check_seed(seed: Any) -> int | None:
    """Seeds are None or integers (numpy integers accepted), >= 0."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise TypeError(f"seed must be an int or None; got {type(seed).__name__}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0; got {seed}")
    return int(seed)
