"""Casau's hybrid automaton on the Landing task: level flight, back-transition, hover, a descent law of ours.

Casau et al. fly level -> transition -> hover (Fig. 5's L -> X -> H branch) but stop at hover;
landing is not in the paper. :class:`CasauLandingController` is :class:`CasauController` with
its references set by a landing law (ours, stated here and in :class:`LandingLaw`):

1. **Cruise**: the level regulator holds the start altitude (the automaton's level mode) until
   the pad is ``back_transition_distance`` ahead.
2. **Back-transition**: the automaton's target becomes hover: L -> X (the level-to-hover
   maneuver) -> H. The nose-up maneuver climbs (the "balloon").
3. **Approach**: the hover regulator flies to the hover point above the pad at the altitude where
   hover began (its error limited to ``position_error_limit`` = 2 m per step of the reference,
   as on the Hover task).
4. **Descent**: once within ``approach_radius`` of the pad's vertical and slower than
   ``approach_speed``, the hover point's altitude moves down at ``descent_rate``, then at
   ``flare_rate`` in the last ``flare_height`` above the touchdown altitude, to
   ``press_depth`` below it (so that the regulator keeps the aircraft on the pad).

Units SI; the pad and the touchdown altitude come from the observation (``x_error`` =
x - x_pad, ``z_error`` = z - z_rest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from tailsitter.controllers.base import EnvRequirements
from tailsitter.controllers.casau import HOVER, LEVEL, RECOVERY, TRANSITION, CasauConfig, CasauController
from tailsitter.controllers.casau_maneuver import Maneuver
from tailsitter.controllers.casau_model import NominalModel, world_to_casau_state
from tailsitter.controllers.lqr import level_trim
from tailsitter.envs.physics.airframes import get_airframe


@dataclass(frozen=True)
class LandingLaw:
    """The landing law's parameters (ours; SI)."""

    back_transition_distance: float = 30.0  # [m] ahead of the pad when the back-transition starts
    approach_radius: float = 0.3  # [m] from the pad's vertical before the descent starts
    approach_speed: float = 0.3  # [m/s] speed below which the descent starts
    descent_rate: float = 1.5  # [m/s] of the hover point's altitude
    flare_height: float = 1.5  # [m] above the touchdown altitude where the rate becomes flare_rate
    flare_rate: float = 0.3  # [m/s]
    press_depth: float = 0.5  # [m] below the touchdown altitude: the hover point's final altitude
    back_transition_mode: str = TRANSITION  # the mode the back-transition flies: transition (14) or recovery (26)
    back_u_rate: float = 2.0  # Φ_u of the level -> hover maneuver u*(t) [1/s]
    back_pitch_rate: float = 3.0  # Φ_θ of its θ*(t) [1/s]
    back_u_final: float = 0.5  # u∞ [m/s] (> 0, Proposition 4): the maneuver ends climbing this slowly

    def __post_init__(self) -> None:
        for name in ("back_transition_distance", "approach_radius", "approach_speed", "descent_rate",
                     "flare_height", "flare_rate", "press_depth", "back_u_rate", "back_pitch_rate", "back_u_final"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"LandingLaw.{name} must be a positive number, got {value!r}")
        if self.back_transition_mode not in (RECOVERY, TRANSITION):
            raise ValueError(f"LandingLaw.back_transition_mode must be {RECOVERY!r} or {TRANSITION!r}, "
                             f"got {self.back_transition_mode!r}")


class CasauLandingController(CasauController):
    """Casau's automaton with the landing law (see the module docstring). ``phase`` is
    ``cruise``, ``back_transition``, ``approach`` or ``descent``."""

    requirements: ClassVar[EnvRequirements] = EnvRequirements(tasks=("landing",), airframes=("casau",),
                                                              control_dt=0.02)

    def __init__(self, config: CasauConfig, layout, law: LandingLaw | None = None):
        for name in ("x_error", "z_error"):
            layout.index(name)  # ValueError if the layout is not the Landing task's
        self.law = law or LandingLaw()
        super().__init__(config, layout)

    @classmethod
    def from_env(cls, env, law: LandingLaw | None = None, **overrides: Any) -> CasauLandingController:
        """Build from a tailsitter env of the Landing task (airframe, control period, layout)."""
        base = getattr(env, "unwrapped", env)
        law = law or LandingLaw()
        overrides.setdefault("target", LEVEL)
        airframe = get_airframe(base.airframe)
        if "back_maneuver" not in overrides:  # the landing law's level -> hover maneuver, from the level trim
            trim = level_trim(NominalModel(airframe), theta=overrides.get("level_pitch", CasauConfig.level_pitch))
            overrides["back_maneuver"] = Maneuver(
                u0=trim.u, u_inf=law.back_u_final, phi_u=law.back_u_rate, t_u=0.0,
                theta0=trim.theta, theta_inf=math.pi / 2, phi_theta=law.back_pitch_rate, t_theta=0.0)
        config = CasauConfig(airframe=airframe, dt=float(base.dt), **overrides)
        return cls(config, base.observation_layout, law)

    def reset(self) -> None:
        super().reset()
        self.phase = "cruise"
        self._cruise_z: float | None = None
        self._hold_z: float | None = None
        self._descent_z: float | None = None

    @property
    def mode(self) -> str | None:  # type: ignore[override]
        return self.automaton.mode

    def _descend(self, z_touch: float) -> float:
        """The hover point's altitude one control step further down the descent [m]."""
        law = self.law
        z = self._descent_z
        rate = law.flare_rate if z - z_touch <= law.flare_height else law.descent_rate
        self._descent_z = max(z - rate * self.config.dt, z_touch - law.press_depth)
        return self._descent_z

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """``[thrust (N), elevator moment (N·m)]`` for one Landing observation."""
        self.reset_if_episode_start(episode_start)
        obs = self.layout.decode(observation)
        law = self.law
        x, z = obs["x"], obs["z"]
        x_pad, z_touch = x - obs["x_error"], z - obs["z_error"]
        if self._cruise_z is None:
            self._cruise_z = z
        if self.phase == "cruise" and x_pad - x <= law.back_transition_distance and self.mode == LEVEL:
            self.phase = "back_transition"
            self.set_target(HOVER)
            if self.law.back_transition_mode == RECOVERY:
                self._enter(self.automaton.command(RECOVERY, self.time), self._xi(obs))
        x_ref, z_ref = None, self._cruise_z
        if self.mode == HOVER and self.phase != "cruise":
            if self._hold_z is None:
                self._hold_z = z
                self.phase = "approach"
            x_ref, z_ref = x_pad, self._hold_z
            speed = math.hypot(obs["vx"], obs["vz"])
            if self.phase == "approach" and abs(x - x_pad) < law.approach_radius and speed < law.approach_speed:
                self.phase = "descent"
                self._descent_z = self._hold_z
            if self.phase == "descent":
                z_ref = self._descend(z_touch)
        # the regulators' references in Casau's NED coordinates (x_c = x, z_c = -z)
        self._task_x_ref = x_ref
        self._task_z_ref = -z_ref
        return self.pitch_action(self.control(self._xi(obs)), obs), state

    @staticmethod
    def _xi(obs: dict) -> np.ndarray:
        return world_to_casau_state(obs["x"], obs["z"], obs["theta"], obs["vx"], obs["vz"], obs["q"])


__all__ = ["CasauLandingController", "LandingLaw"]
