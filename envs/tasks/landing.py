"""Landing: from level flight, back-transition to hover and land vertically on a pad (``TailSitter/Landing-v0``).

The other half of a tail-sitter's mission. The aircraft starts in level flight at its cruise
trim (:func:`tailsitter.envs.physics.trim.level_trim` at the airframe's
:class:`~tailsitter.envs.physics.airframes.TransitionProfile` speed: 13.2 m/s at θ = 10.1° for
``casau``, 20 m/s at 4.0° for ``pucci``), ``pad_distance`` ahead of a landing pad on the ground.
It must pitch up to hover (the back-transition, which usually climbs: the "balloon"), fly to
the pad and land on its tail.

Ground contact is read from the airframe's collision geometry in closed form
(:meth:`tailsitter.envs.physics.ground.GroundClearance.clearance`: its lowest point within
:data:`CONTACT_HEIGHT` of the ground). The first step in contact is the touchdown; it is a
landing (the episode ends with ``terminated=True``, ``info["finished"]=True`` and
``info["is_success"]=True``) when

- the descent speed at touchdown (the larger of -vz at the last step before contact and at the
  first in contact, 20 ms apart at the default control period) is at most ``touchdown_speed``,
- the pitch is within ``touchdown_pitch`` of vertical and the centre of mass within
  ``pad_radius`` of the pad's centre, horizontally,
- and the aircraft then stays on the ground (its lowest point never higher than
  :data:`BOUNCE_HEIGHT`) for ``settle_time``.

A touchdown outside those limits, or a bounce, ends the episode at once (``finished``, not a
success); contact faster than the airframe's ``touchdown_speed`` is a crash (the env's rule).
Episode memory (and the benchmark's metrics, :attr:`LandingTask.metrics`): ``balloon``, the
altitude gained above the start [m]; ``time_to_hover`` [s], the first instant in hover (pitch
within ``hover_pitch`` of vertical and speed below ``hover_speed``); ``touchdown_speed`` [m/s];
``pad_distance`` [m] at touchdown (NaN until they happen).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from tailsitter.envs.frames import HOVER_PITCH
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.physics.ground import GroundClearance
from tailsitter.envs.physics.model import build_model
from tailsitter.envs.physics.trim import level_trim
from tailsitter.envs.tasks.base import RewardWeights, Task, Tracking
from tailsitter.envs.tasks.reference import ReferenceGeometry
from tailsitter.envs.tasks.registry import register_task

CONTACT_HEIGHT = 0.005
"""The lowest point within this height of the ground [m] counts as in contact (MuJoCo's soft
contact lets a resting aircraft sink about a millimetre into it)."""

BOUNCE_HEIGHT = 0.05
"""After touchdown, the lowest point higher than this [m] is a bounce."""


@dataclass(frozen=True)
class LandingConfig:
    """Back-transition and land on a pad (see the module docstring).

    Attributes:
        altitude: start altitude [m]; speed: start speed [m/s] (None: the airframe's transition
            profile's target speed, its level-flight speed); the start pitch, thrust and torque
            are the level trim at that speed.
        pad_distance: the pad's centre, ahead of the start [m] (on the ground, z = 0).
        duration [s]; reset_noise: uniform half-widths on the start state (SI).
        touchdown_speed [m/s], touchdown_pitch [rad], pad_radius [m], settle_time [s]: the
            landing's limits.
        hover_pitch [rad], hover_speed [m/s]: what counts as hover (``time_to_hover``).
        landing_bonus: the ``landing`` reward term, paid once on a landing (a touchdown outside
            the limits or a bounce earns none; contact faster than the airframe's touch-down speed
            is a crash, the env's penalty).
        time_penalty: the ``time`` term, per step in the air (landing sooner pays).
        weights: ``position`` per m of distance to the touchdown point and ``attitude`` per rad
            from vertical, both as potentials (the ``approach`` term is the potential's gain over
            the step, so the sum over an episode is fixed by its start and end: flying longer or
            ending earlier earns nothing by itself); ``velocity`` per m/s of descent faster than
            ``touchdown_speed`` + ½ s⁻¹ × height, ``effort``, ``alive`` per step.
    """

    altitude: float = 20.0
    speed: float | None = None
    pad_distance: float = 60.0
    duration: float = 60.0
    reset_noise: dict = field(default_factory=lambda: {"x": 10.0, "z": 2.0, "theta": 0.02, "vx": 0.5, "vz": 0.3,
                                                       "q": 0.02})
    touchdown_speed: float = 0.5
    touchdown_pitch: float = math.radians(10.0)
    pad_radius: float = 1.0
    settle_time: float = 1.0
    hover_pitch: float = math.radians(10.0)
    hover_speed: float = 1.0
    landing_bonus: float = 100.0
    time_penalty: float = 0.02
    weights: RewardWeights = RewardWeights(alive=0.0, position=1.0, velocity=0.5, attitude=1.0)


@lru_cache(maxsize=16)
def _ground(airframe: Airframe) -> GroundClearance:
    return GroundClearance(build_model(airframe, 0.005))


class LandingTask(Task):
    """``TailSitter/Landing-v0``: back-transition from level flight and land on a pad.

    Task block: ``x_error`` = x - x_pad [m], ``z_error`` = z - z_rest [m] (the centre of mass
    above its altitude when standing on the pad), ``theta_error`` = wrap(θ - π/2) [rad],
    ``touched_down`` (1 once the aircraft has touched the ground, else 0).
    """

    name = "landing"
    env_id = "TailSitter/Landing-v0"
    config_class = LandingConfig
    default_airframe = "casau"
    observation_names = ("x_error", "z_error", "theta_error", "touched_down")
    tracking = Tracking("distance to the touchdown point", "length")
    metrics = {"balloon": ("altitude gained above the start", "length"),
               "time_to_hover": ("time to hover", "time"),
               "touchdown_speed": ("descent speed at touchdown", "speed"),
               "pad_distance": ("distance to the pad at touchdown", "length")}
    """Episode-memory entries the benchmark reports per episode: (label, quantity)."""

    def __init__(self, airframe: Airframe, config: LandingConfig | None = None):
        config = config or LandingConfig()
        super().__init__(airframe, config)
        c = self.config
        for name in ("pad_distance", "touchdown_speed", "touchdown_pitch", "pad_radius", "settle_time",
                     "hover_pitch", "hover_speed"):
            if not getattr(c, name) > 0:
                raise ValueError(f"LandingConfig.{name} must be positive, got {getattr(c, name)!r}")
        for name in ("landing_bonus", "time_penalty"):
            if not getattr(c, name) >= 0:
                raise ValueError(f"LandingConfig.{name} must be >= 0, got {getattr(c, name)!r}")
        speed = c.speed
        if speed is None:
            if airframe.transition is None:
                raise ValueError(f"airframe {airframe.name!r} has no transition profile: give LandingConfig.speed")
            speed = airframe.transition.target_speed
        self.trim = level_trim(airframe, float(speed))  # ValueError without surfaces or a trim
        self.ground = _ground(airframe)
        self.pad = (float(c.pad_distance), 0.0)
        self.z_rest = self.ground.resting_altitude(HOVER_PITCH)

    def default_state(self):
        t = self.trim
        return {"x": 0.0, "z": self.config.altitude, "theta": t.theta, "vx": t.speed, "vz": 0.0, "q": 0.0}

    # --- the episode's memory ----------------------------------------------------------------------

    def _potential(self, xp, s):
        """Φ: minus the weighted distance to the touchdown point [m] and pitch from vertical [rad]."""
        w = self.config.weights
        return -(w.position * self.tracking_error(xp, 0.0, s, None)
                 + w.attitude * xp.abs(xp.wrap_angle(s.theta - HOVER_PITCH)))

    def start_episode(self, xp, s):
        zero = 0.0 * s.z
        nan = zero + math.nan
        potential = self._potential(xp, s)
        return {"touched": zero > 1.0, "bounced": zero > 1.0, "t_touch": nan, "touchdown_speed": nan,
                "touchdown_pitch": nan, "pad_distance": nan, "time_to_hover": nan, "z_start": s.z, "z_max": s.z,
                "balloon": zero, "vz_before": s.vz, "potential": potential, "potential_before": potential}

    def update_episode(self, xp, t, s, ep):
        c = self.config
        clearance = self.ground.clearance(xp, s.z, s.theta)
        contact = clearance <= CONTACT_HEIGHT
        first = contact & xp.logical_not(ep["touched"])
        pitch_error = xp.abs(xp.wrap_angle(s.theta - HOVER_PITCH))
        hovering = (pitch_error < c.hover_pitch) & (xp.hypot(s.vx, s.vz) < c.hover_speed)
        z_max = xp.maximum(ep["z_max"], s.z)
        return {
            "touched": ep["touched"] | contact,
            "bounced": ep["bounced"] | (ep["touched"] & (clearance > BOUNCE_HEIGHT)),
            "t_touch": xp.where(first, t, ep["t_touch"]),
            "touchdown_speed": xp.where(first, xp.maximum(-ep["vz_before"], -s.vz), ep["touchdown_speed"]),
            "touchdown_pitch": xp.where(first, pitch_error, ep["touchdown_pitch"]),
            "pad_distance": xp.where(first, xp.abs(s.x - self.pad[0]), ep["pad_distance"]),
            "time_to_hover": xp.where(hovering & xp.isnan(ep["time_to_hover"]), t, ep["time_to_hover"]),
            "z_start": ep["z_start"],
            "z_max": z_max,
            "balloon": z_max - ep["z_start"],
            "vz_before": s.vz,
            "potential": self._potential(xp, s),
            "potential_before": ep["potential"],
        }

    def _within_limits(self, ep):
        c = self.config
        return ((ep["touchdown_speed"] <= c.touchdown_speed) & (ep["touchdown_pitch"] <= c.touchdown_pitch)
                & (ep["pad_distance"] <= c.pad_radius))

    def _settled(self, t, ep):
        return ep["touched"] & (t - ep["t_touch"] >= self.config.settle_time - 1e-9)

    # --- every step --------------------------------------------------------------------------------

    def observation(self, xp, t, s, ep):
        return (s.x - self.pad[0], s.z - self.z_rest, xp.wrap_angle(s.theta - HOVER_PITCH),
                xp.where(ep["touched"], 1.0, 0.0))

    def tracking_error(self, xp, t, s, ep):
        return xp.hypot(s.x - self.pad[0], s.z - self.z_rest)

    def is_finished(self, xp, t, s, ep):
        return ep["touched"] & (ep["bounced"] | xp.logical_not(self._within_limits(ep)) | self._settled(t, ep))

    def is_success(self, xp, t, s, ep):
        return self._settled(t, ep) & self._within_limits(ep) & xp.logical_not(ep["bounced"])

    def reward_terms(self, xp, t, s, ep, effort):
        c, w = self.config, self.config.weights
        height = xp.maximum(s.z - self.z_rest, 0.0)
        safe_descent = c.touchdown_speed + 0.5 * height
        finished = self.is_finished(xp, t, s, ep)
        landed = self.is_success(xp, t, s, ep)  # at the episode's last step only
        return {
            "alive": w.alive,
            "time": xp.where(ep["touched"], 0.0, -c.time_penalty),
            "approach": ep["potential"] - ep["potential_before"],
            "velocity": -w.velocity * xp.maximum(-s.vz - safe_descent, 0.0),
            "effort": -w.effort * effort,
            "landing": c.landing_bonus * (finished & landed),
        }

    # --- what the viewers draw ---------------------------------------------------------------------

    def reference_geometry(self, start, ep, control_dt):
        x, r = self.pad[0], self.config.pad_radius
        return ReferenceGeometry(points=(("pad", self.pad),),
                                 polylines=(("pad_area", np.array([[x - r, 0.0], [x + r, 0.0]])),))


register_task(LandingTask)
