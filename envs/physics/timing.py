"""The control period and the physics step: defaults per integrator, and the three ways of giving them."""

from __future__ import annotations

import math

from tailsitter.envs.checks import positive, positive_int

DEFAULT_CONTROL_DT = 0.02
"""Control period [s] when neither ``control_dt`` nor ``frame_skip`` is given."""

MAX_DEFAULT_PHYSICS_DT = {"RK4": 0.005, "Euler": 0.002, "implicitfast": 0.002, "implicit": 0.002}
"""Largest physics step [s] chosen by default per integrator (the step is the largest that divides
the control period and is at most this): RK4 at 5 ms errs below 3e-6 of the distance flown over
5 s open loop, semi-implicit Euler at 2 ms 3e-3 (``scripts/bench_integrators.py``)."""


def default_physics_dt(control_dt: float, integrator: str) -> float:
    """The largest step [s] that divides ``control_dt`` and is at most the integrator's default."""
    substeps = math.ceil(control_dt / MAX_DEFAULT_PHYSICS_DT[integrator] - 1e-9)
    return control_dt / substeps


def control_and_physics_steps(control_dt, physics_dt, frame_skip, integrator: str) -> tuple[float, float]:
    """``(control_dt, physics_dt)`` [s] from the three ways of giving them: ``control_dt`` [s],
    ``physics_dt`` [s] and ``frame_skip`` (substeps per control step); the defaults fill the rest."""
    if control_dt is not None:
        control_dt = positive("control_dt", control_dt, "s")
    if physics_dt is not None:
        physics_dt = positive("physics_dt", physics_dt, "s")
    if frame_skip is not None:
        frame_skip = positive_int("frame_skip", frame_skip)
        if physics_dt is None:
            physics_dt = (control_dt / frame_skip) if control_dt is not None else MAX_DEFAULT_PHYSICS_DT[integrator]
        if control_dt is not None and abs(control_dt - frame_skip * physics_dt) > 1e-12:
            raise ValueError(
                f"give frame_skip or control_dt, not both inconsistent: {frame_skip} x {physics_dt} s != {control_dt} s"
            )
        return frame_skip * physics_dt, physics_dt
    if control_dt is None:
        control_dt = DEFAULT_CONTROL_DT
    if physics_dt is None:
        physics_dt = default_physics_dt(control_dt, integrator)
    return control_dt, physics_dt
