"""What the viewers read of a policy: a hybrid controller's mode (by duck typing: they import no
policy; flying a policy while recording is :mod:`tailsitter.controllers.recorded_flights`)."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any


def default_modes(policy) -> tuple[str, ...] | None:
    """The mode names a policy lists (``modes``/``MODES`` on it or its module's ``MODES``), or None."""
    if policy is None:
        return None
    modes = getattr(policy, "modes", None) or getattr(policy, "MODES", None)
    if modes is None:
        modes = getattr(inspect.getmodule(type(policy)), "MODES", None)
    return tuple(modes) if modes else None


def has_modes(policy) -> bool:
    """Whether ``policy`` is a hybrid controller whose ``mode`` is worth logging (it lists its
    modes, in ``modes``/``MODES`` or its module's ``MODES``, or sets ``mode`` on itself)."""
    return policy is not None and (default_modes(policy) is not None or "mode" in vars(policy))


def mode_reader(policy: Any = None, mode_fn: Callable[[], str | None] | None = None) -> Callable[[], str | None] | None:
    """``mode_fn``, or a reader of ``policy.mode``, or None; giving both is an error."""
    if mode_fn is not None and policy is not None:
        raise ValueError("give either policy or mode_fn, not both")
    if mode_fn is not None and not callable(mode_fn):
        raise TypeError(f"mode_fn must be callable, got {type(mode_fn).__name__}")
    if policy is not None:
        return lambda: getattr(policy, "mode", None)
    return mode_fn
