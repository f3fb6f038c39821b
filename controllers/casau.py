"""Casau, Cabecinhas, Silvestre: the hybrid hover / transition / level / recovery controller as a Policy.

The hybrid automaton of Section IV (Fig. 5; :mod:`tailsitter.controllers.casau_automaton`) with
four modes and the edges (H, X), (X, L), (L, X), (X, H), (H, R), (X, R), (L, R), (R, H):

- ``hover`` (H) and ``level`` (L): LQR at the hover and level equilibria with integrator states
  (Section VI-A; :mod:`tailsitter.controllers.lqr`). Hover integrates the x and z position errors,
  level integrates the altitude and forward-speed errors.
- ``transition`` (X): the tracking law (14) around the reference maneuver u*(t), θ*(t) of Section V,
  whose w*(t) and inputs come from inverting the nominal model (8)
  (:mod:`tailsitter.controllers.casau_maneuver`, :mod:`tailsitter.controllers.casau_laws`).
- ``recovery`` (R): the backstepping law (26) with the gains of Section VII-A.

Units and frames: the controller works in Casau's variables ξ = (u, w, q, θ, x_c, z_c) (body
velocities along the nose and towards the belly, NED position), converted from the observation
in ONE place (:func:`tailsitter.controllers.casau_model.world_to_casau_state`). The paper's
specific inputs τ_u = T_eff/m [m/s²] and τ_q [rad/s²] become the action
``[thrust (N), elevator moment (N·m)]`` through the nominal model, which cancels the passive
pitching moment of the stabiliser (``torque = I τ_q - M_passive(ξ)``) and the slipstream drag.

Choices the paper leaves open (ours, stated once here):

- Guard sets are balls in a scaled Euclidean norm of the error (ũ, w̃, q̃, θ̃) only (not of the
  inputs, not of the position); the scales and radii are in :class:`GuardConfig`. ε = 2 (paper)
  is the transition tracking-error radius in SI units (m/s, rad/s, rad).
- The transition starts when the hover controller has held the state inside the lower hover
  ball for ``hover_dwell`` seconds and the error to v*(0) is below ε0.
- u∞ and θ∞ of the maneuver are our model's level trim (θ = 10°).
- σ(s) = tanh(s); the removable singularities of (26d) are evaluated in closed form; q̇* is the
  derivative of q* along the nominal model.
- Where the task gives a reference position (the Hover task's hover point, the Transition task's
  altitude), the hover and level regulators track it with the error limited to
  ``position_error_limit`` and ``altitude_error_limit``; elsewhere, as in the paper, they hold the
  position where their mode was entered.
- The elevator-moment bound is the airframe's ``torque_max`` (the plant's authority, set with
  ``airframe=CASAU.with_changes(torque_max=...)``; 4 N·m for the ``casau`` preset). The paper
  assumes full authority (Section VI-C: "the elevator has full control authority").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from tailsitter.controllers.base import EnvRequirements, Policy
from tailsitter.controllers.casau_elevator import deflection_for_moment
from tailsitter.controllers.casau_automaton import (  # noqa: F401 (re-exported)
    EDGES,
    HOVER,
    LEVEL,
    MODES,
    RECOVERY,
    TRANSITION,
    Automaton,
    GuardConfig,
    GuardPoints,
    error_norm,
)
from tailsitter.controllers.casau_laws import RecoveryGains, TransitionGains, recovery_law, transition_law
from tailsitter.controllers.casau_maneuver import Maneuver, ReferenceTrajectory
from tailsitter.controllers.casau_model import XC, ZC, NominalModel, world_to_casau_state
from tailsitter.controllers.lqr import (  # noqa: F401 (re-exported)
    HOVER_WEIGHTS,
    LEVEL_WEIGHTS,
    LinearRegulator,
    RegulatorWeights,
    Trim,
    design_regulator,
    hover_trim,
    level_trim,
)
from tailsitter.envs.layout import ObservationLayout
from tailsitter.envs.physics.airframes import Airframe, get_airframe


@dataclass(frozen=True)
class CasauConfig:
    """Everything the hybrid controller needs.

    Attributes:
        airframe: the airframe the nominal model, trims, gains and action bounds come from.
        dt: control period [s] (the controller's clock).
        level_pitch: θ of the level trim [rad] (paper: 10°).
        target: the mode the automaton drives to, ``"level"`` or ``"hover"`` (changeable in flight
            with :meth:`CasauController.set_target`).
        maneuver: the hover -> level maneuver (Fig. 7; u_inf, theta_inf None: the level trim).
        back_maneuver: the level -> hover maneuver (None: ours, see :class:`CasauController`).
        transition, recovery, guards: gains of (14), (26) and the guard sets.
        hover_weights, level_weights: Bryson weights and integrators of the two LQRs.
        initial_mode: the first mode (None: chosen from the first observation).
        position_error_limit: on the Hover task the hover regulator tracks the task's hover point
            (from ``x_error``, ``z_error``) with the error limited to this [m] (ours).
        altitude_error_limit: on the Transition task the level regulator tracks the task's altitude
            (from ``z_error``) with the error limited to this [m] (ours; 1 m, the LQR's Bryson
            deviation: a larger step leaves the level ball). None: hold the altitude where level
            flight was entered (the paper's reading).
    """

    airframe: Airframe
    dt: float = 0.02
    level_pitch: float = math.radians(10.0)
    target: str = LEVEL
    maneuver: Maneuver = field(default_factory=Maneuver)
    back_maneuver: Maneuver | None = None
    transition: TransitionGains = field(default_factory=TransitionGains)
    recovery: RecoveryGains = field(default_factory=RecoveryGains)
    guards: GuardConfig = field(default_factory=GuardConfig)
    hover_weights: RegulatorWeights = HOVER_WEIGHTS
    level_weights: RegulatorWeights = LEVEL_WEIGHTS
    initial_mode: str | None = None
    position_error_limit: float = 2.0
    altitude_error_limit: float | None = 1.0

    def __post_init__(self) -> None:
        if not (self.position_error_limit > 0 and math.isfinite(self.position_error_limit)):
            raise ValueError(f"position_error_limit must be a positive number of metres, got {self.position_error_limit}")
        a = self.altitude_error_limit
        if a is not None and not (isinstance(a, (int, float)) and a > 0 and math.isfinite(a)):
            raise ValueError(f"altitude_error_limit must be a positive number of metres or None, got {a!r}")
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"dt must be a positive number of seconds, got {self.dt}")
        if self.target not in (LEVEL, HOVER):
            raise ValueError(f"target must be 'level' or 'hover', got {self.target!r}")
        if self.initial_mode is not None and self.initial_mode not in MODES:
            raise ValueError(f"initial_mode must be one of {MODES} or None, got {self.initial_mode!r}")


def _limited(value: float, reference: float | None, limit: float | None, fallback: float) -> float:
    """``reference`` approached from ``value`` by at most ``limit`` (same unit); ``fallback`` without one."""
    if reference is None or limit is None:
        return fallback
    return value + min(max(reference - value, -limit), limit)


class CasauController(Policy):
    """Casau et al.'s hybrid automaton as a :class:`Policy`.

    ``mode`` is the current mode (``hover``, ``transition``, ``level``, ``recovery``);
    ``mode_history`` lists ``(time [s], mode)`` at every switch (the first entry at t = 0). The
    level -> hover maneuver (Section V: "a pitch up maneuver at constant forward speed"; the speed
    is brought down to u = 1 m/s only once the nose is nearly up) has parameters of ours.

    Args:
        config: :class:`CasauConfig`.
        layout: the env's observation layout (needs the state block; a task block with
            ``x_error``/``z_error`` gives the regulators their references).
    """

    #: Casau's trims, guards and gains are designed for the casau airframe; 20 ms, the env's default.
    requirements: ClassVar[EnvRequirements] = EnvRequirements(
        tasks=("hover", "transition", "recovery", "landing"), airframes=("casau",), control_dt=0.02
    )

    def __init__(self, config: CasauConfig, layout: ObservationLayout):
        for name in ("x", "z", "cos_theta", "sin_theta", "vx", "vz", "q"):
            layout.index(name)  # ValueError if the layout lacks the state block
        self.config = config
        self.layout = layout
        self.model = NominalModel(config.airframe)
        af = config.airframe
        self.thrust_bounds = (af.thrust_min, af.thrust_max)
        self.torque_bound = af.torque_max
        self.hover_trim: Trim = hover_trim(self.model)
        self.level_trim: Trim = level_trim(self.model, theta=config.level_pitch)
        self.hover_lqr = design_regulator(self.model, self.hover_trim, config.hover_weights)
        self.level_lqr = design_regulator(self.model, self.level_trim, config.level_weights)
        self.maneuver = config.maneuver.completed(self.level_trim.u, self.level_trim.theta)
        self.reference_to_level = ReferenceTrajectory(self.model, self.maneuver, w0=0.0)
        back = config.back_maneuver or Maneuver(
            u0=self.level_trim.u, u_inf=1.0, phi_u=1.0, t_u=3.0,
            theta0=self.level_trim.theta, theta_inf=math.pi / 2, phi_theta=0.7, t_theta=0.0,
        )
        self.reference_to_hover = ReferenceTrajectory(self.model, back, w0=self.level_trim.w)
        points = GuardPoints(self.hover_trim.xi, self.level_trim.xi, self.reference_to_level(0.0)[0],
                             self.reference_to_hover(0.0)[0])
        self.automaton = Automaton(config.guards, points)
        self.reset()

    @classmethod
    def from_env(cls, env, **overrides: Any) -> CasauController:
        """Build from a tailsitter env (reads its airframe, control period [s] and observation layout).

        The automaton drives to hover on the Hover and Recovery tasks and to level flight
        otherwise, unless ``target`` is given (Casau's run 1 recovers and goes on to level). On
        the Landing task, ``make_policy("casau", env)`` builds its subclass
        :class:`~tailsitter.controllers.casau_landing.CasauLandingController` (the automaton with a
        landing law). ``overrides`` are :class:`CasauConfig` fields.
        """
        base = getattr(env, "unwrapped", env)
        task = getattr(getattr(base, "task", None), "name", None)
        overrides.setdefault("target", HOVER if task in ("hover", "recovery") else LEVEL)
        config = CasauConfig(airframe=get_airframe(base.airframe), dt=float(base.dt), **overrides)
        return cls(config, base.observation_layout)

    # --- episode state ----------------------------------------------------------------------

    @property
    def mode(self) -> str | None:  # type: ignore[override]
        """The automaton's current mode (None before the first step)."""
        return self.automaton.mode

    @property
    def mode_history(self) -> list[tuple[float, str]]:
        """``(time [s], mode)`` at every switch."""
        return self.automaton.history

    def reset(self) -> None:
        """Forget the previous episode: mode, clock, integrators, task references."""
        self.target = self.config.target
        self.time = 0.0
        self.automaton.reset()
        self._mode_entry_xi: np.ndarray | None = None
        self._integrals = np.zeros(0)
        self._reference: ReferenceTrajectory | None = None
        self._last_torque = 0.0
        self.last_tracking_error = 0.0
        self._task_x_ref: float | None = None
        self._task_z_ref: float | None = None

    def _enter(self, mode: str, xi: np.ndarray) -> None:
        """Entry actions of a mode: remember ξ, reset the integrators, pick the reference."""
        self._mode_entry_xi = xi.copy()
        if mode == HOVER:
            self._integrals = np.zeros(len(self.config.hover_weights.integrated))
        elif mode == LEVEL:
            self._integrals = np.zeros(len(self.config.level_weights.integrated))
        elif mode == TRANSITION:
            self._reference = self.reference_to_level if self.target == LEVEL else self.reference_to_hover

    def set_target(self, target: str) -> None:
        """Drive the automaton to ``"level"`` or back to ``"hover"`` (Fig. 5's L -> X -> H branch)."""
        if target not in (LEVEL, HOVER):
            raise ValueError(f"target must be 'level' or 'hover', got {target!r}")
        self.target = target

    def _maneuver_time(self) -> float:
        return self.time - self.automaton.entry_time

    def current_reference(self) -> tuple[float, float, float, float] | None:
        """(u* [m/s], w* [m/s], q* [rad/s], θ* [rad]) of the transition reference now, or None outside transition."""
        if self.mode != TRANSITION or self._reference is None:
            return None
        xi, _, _ = self._reference(self._maneuver_time())
        return float(xi[0]), float(xi[1]), float(xi[2]), float(xi[3])

    # --- mode controllers --------------------------------------------------------------------

    def _hover(self, xi: np.ndarray) -> tuple[float, float]:
        ref = self.hover_trim.xi.copy()
        limit = self.config.position_error_limit
        # the Hover task's point (both coordinates); on other tasks the point where hover was entered
        hover_point = self._task_x_ref is not None and self._task_z_ref is not None
        ref[XC] = _limited(xi[XC], self._task_x_ref if hover_point else None, limit, float(self._mode_entry_xi[XC]))
        ref[ZC] = _limited(xi[ZC], self._task_z_ref if hover_point else None, limit, float(self._mode_entry_xi[ZC]))
        thrust, torque, self._integrals = self.hover_lqr.command(xi, ref, self._integrals, self.config.dt)
        return thrust, torque

    def _level(self, xi: np.ndarray) -> tuple[float, float]:
        ref = self.level_trim.xi.copy()
        ref[ZC] = _limited(xi[ZC], self._task_z_ref, self.config.altitude_error_limit, float(self._mode_entry_xi[ZC]))
        thrust, torque, self._integrals = self.level_lqr.command(xi, ref, self._integrals, self.config.dt)
        return thrust, torque

    def _transition(self, xi: np.ndarray) -> tuple[float, float]:
        t = self._maneuver_time()
        xi_ref, thrust_ref, _ = self._reference(t)
        return transition_law(self.model, self.config.transition, xi, xi_ref, thrust_ref,
                              self._reference.pitch_acceleration(t))

    def _recovery(self, xi: np.ndarray) -> tuple[float, float]:
        return recovery_law(self.model, self.config.recovery, xi, self._last_torque)

    # --- Policy interface --------------------------------------------------------------------

    def control(self, xi: np.ndarray) -> np.ndarray:
        """One control step from Casau's ξ (SI): update the mode, then ``[thrust N, torque N·m]`` (clipped)."""
        tracking_error = None
        if self.mode == TRANSITION:
            tracking_error = error_norm(xi, self._reference(self._maneuver_time())[0])
            self.last_tracking_error = tracking_error
        entered = self.automaton.step(xi, self.time, self.target == LEVEL, self.config.initial_mode, tracking_error)
        if entered is not None:
            self._enter(entered, xi)
        law = {HOVER: self._hover, LEVEL: self._level, TRANSITION: self._transition, RECOVERY: self._recovery}[self.mode]
        thrust, torque = law(xi)
        thrust = min(max(thrust, self.thrust_bounds[0]), self.thrust_bounds[1])
        torque = min(max(torque, -self.torque_bound), self.torque_bound)
        self._last_torque = torque
        self.time += self.config.dt
        return np.array([thrust, torque], dtype=np.float32)

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """``[thrust (N), elevator moment (N·m)]`` for one observation (shape ``(layout.size,)``)."""
        self.reset_if_episode_start(episode_start)
        obs = self.layout.decode(observation)  # ValueError on wrong shape / non-finite entries
        xi = world_to_casau_state(obs["x"], obs["z"], obs["theta"], obs["vx"], obs["vz"], obs["q"])
        # The task's reference position in Casau's NED coordinates (x_c = x, z_c = -z): the Hover
        # task's hover point (x_error and z_error), the Transition task's altitude (z_error only).
        # Elsewhere (Recovery) the regulators hold the point where their mode was entered, as in
        # the paper: its run 1 hovers wherever the recovery ended before the transition.
        self._task_x_ref = obs["x"] - obs["x_error"] if "x_error" in obs else None
        self._task_z_ref = -(obs["z"] - obs["z_error"]) if "z_error" in obs else None
        return self.pitch_action(self.control(xi), obs), state

    def pitch_action(self, action: np.ndarray, obs: dict) -> np.ndarray:
        """``[thrust, elevator moment]`` as the env's action: itself for a torque input; with a
        surface elevator (``elevator="surface"``), the moment as the deflection [rad] that gives
        it at the measured state and the commanded thrust ((4) inverted, calm air)."""
        if self.config.airframe.elevator is not None:
            world = (obs["x"], obs["z"], obs["theta"], obs["vx"], obs["vz"], obs["q"])
            action[1] = deflection_for_moment(self.config.airframe, world, float(action[0]), float(action[1]))
        return action
