"""Benchmark conditions: nominal and the sweep points (gust, mass, aerodynamics, noise, actuator lag,
elevator) as env arguments."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from tailsitter.envs.sensors import SENSOR_NOISE_PRESETS
from tailsitter.envs.tasks import task_class

SWEEPS = ("wind", "mass", "aero", "noise", "actuator_lag", "elevator")
SWEEP_VALUES = {
    "wind": (0.0, 2.5, 5.0, 7.5, 10.0),  # one-cosine gust amplitude [m/s]
    "mass": (0.8, 0.9, 1.0, 1.1, 1.2),  # true mass (and pitch inertia) / nominal [-]
    "aero": (0.6, 0.8, 1.0, 1.2, 1.4),  # true c_L, c_D / nominal [-]
    "noise": (0.0, 1.0, 2.0, 5.0, 10.0),  # multiple of Casau's sensor noise [-]
    "actuator_lag": (0.0, 0.02, 0.05, 0.1),  # first-order time constant of thrust and pitch input [s]
    "elevator": (0.0, 1.0),  # 0: the pitch action is a torque, 1: a surface elevator's deflection
}
SWEEP_LABELS = {
    "wind": "gust amplitude [m/s]",
    "mass": "mass scale (true / nominal)",
    "aero": "aerodynamic coefficient scale (true / nominal)",
    "noise": "sensor noise (multiple of Casau VII-A)",
    "actuator_lag": "actuator time constant, thrust and pitch [s]",
    "elevator": "elevator (0 torque, 1 surface)",
}
GUST_START = 1.0
"""Start of the swept one-cosine gust [s]."""
GUST_DURATION = 1.0
"""Duration of the swept gust [s]."""


@dataclass(frozen=True)
class Condition:
    """One flight condition: the nominal one or a point of a robustness sweep.

    Attributes:
        sweep: ``"nominal"`` or one of :data:`SWEEPS`.
        value: the swept parameter (see :data:`SWEEP_LABELS` for its unit; 0 when nominal).
        gust: a one-cosine gust spec (:mod:`tailsitter.envs.wind`) added to the env's wind, or None.
        sensor_noise: the env's ``sensor_noise`` (a dict of standard deviations, SI), or None.
        randomization: the vector env's ``randomization`` (factors on mass, inertia and
            aerodynamic forces, drawn per aircraft; here degenerate ranges: every aircraft gets
            the swept factor), or None. The policies are built on the nominal aircraft, so a
            mass or aerodynamic sweep is a real model mismatch.
        env_kwargs: further env arguments (``actuators``, ``elevator``), or None.
    """

    sweep: str = "nominal"
    value: float = 0.0
    gust: dict | None = None
    sensor_noise: dict | None = None
    randomization: dict | None = None
    env_kwargs: dict | None = None


def sweep_conditions(sweep: str, gust_direction: tuple[float, float] = (0.0, 1.0), values=None) -> list[Condition]:
    """The conditions of one sweep (``wind``, ``mass``, ``aero``, ``noise``) at ``values``
    (default :data:`SWEEP_VALUES`); the gust blows along the world direction ``gust_direction``."""
    if sweep not in SWEEPS:
        raise ValueError(f"unknown sweep {sweep!r}; expected some of {SWEEPS}")
    out = []
    for v in values or SWEEP_VALUES[sweep]:
        v = float(v)
        if sweep == "wind":
            gust = {"type": "gust", "amplitude": v, "direction": tuple(gust_direction), "start": GUST_START,
                    "duration": GUST_DURATION} if v else None
            out.append(Condition("wind", v, gust=gust))
        elif sweep == "mass":
            out.append(Condition("mass", v, randomization={"mass": (v, v), "inertia": (v, v)}))
        elif sweep == "aero":
            out.append(Condition("aero", v, randomization={"aero_scale": (v, v)}))
        elif sweep == "actuator_lag":
            out.append(Condition("actuator_lag", v, env_kwargs={"actuators": {"thrust_lag": v, "pitch_lag": v}}))
        elif sweep == "elevator":
            out.append(Condition("elevator", v, env_kwargs={"elevator": "surface" if v else "torque"}))
        else:
            base = SENSOR_NOISE_PRESETS["casau"]
            noise = {k: v * getattr(base, k) for k in ("position", "velocity", "pitch", "pitch_rate")}
            out.append(Condition("noise", v, sensor_noise=noise))
    return out


def condition_env_kwargs(task: str, condition: Condition,
                         policy_env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """The env keyword arguments of ``task`` flown under ``condition`` by a policy that needs
    ``policy_env_kwargs`` (its airframe, control period...).

    A swept gust blows on top of the wind the env would have (the policy's, else the task's
    default, read from the task class: Hover's light Dryden turbulence).
    """
    kwargs = dict(policy_env_kwargs or {})
    if condition.gust is not None:
        wind = kwargs.get("wind", "default")
        if isinstance(wind, str) and wind == "default":
            wind = task_class(task).default_wind
        kwargs["wind"] = condition.gust if wind is None else {"type": "sum", "components": [wind, condition.gust]}
    if condition.sensor_noise is not None:
        kwargs["sensor_noise"] = dict(condition.sensor_noise)
    if condition.randomization is not None:
        kwargs["randomization"] = dict(condition.randomization)
    if condition.env_kwargs is not None:
        kwargs.update(condition.env_kwargs)
    return kwargs
