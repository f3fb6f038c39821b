"""Casau et al.'s hybrid automaton (Section IV, Fig. 5): modes, edges, the guard (jump) sets and the switching logic."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tailsitter.controllers.casau_model import TH, Q, U, W
from tailsitter.envs.frames import wrap_angle

HOVER, TRANSITION, LEVEL, RECOVERY = "hover", "transition", "level", "recovery"
MODES = (HOVER, TRANSITION, LEVEL, RECOVERY)
EDGES = frozenset({
    (HOVER, TRANSITION), (TRANSITION, LEVEL), (LEVEL, TRANSITION), (TRANSITION, HOVER),
    (HOVER, RECOVERY), (TRANSITION, RECOVERY), (LEVEL, RECOVERY), (RECOVERY, HOVER),
})
"""The automaton's edges, Section IV-2."""


@dataclass(frozen=True)
class GuardConfig:
    """Guard sets (Section IV-5) as balls of ``‖(ũ/s_u, w̃/s_w, q̃/s_q, θ̃/s_θ)‖₂`` (our choice of norm).

    Attributes:
        scales: (s_u [m/s], s_w [m/s], s_q [rad/s], s_θ [rad]) of the hover and level balls.
        hover_low, hover_high: h, h̄; level_low, level_high: l, l̄ (dimensionless, low < high:
            hysteresis).
        epsilon0, epsilon: transition start and tracking radii, in SI units (scales 1; ε = 2 is the
            paper's). epsilon0 covers the 1 m/s between hover (u = 0) and Fig. 7's u0 = 1 m/s.
        hover_dwell: time inside the lower hover ball before a transition may start [s].
    """

    scales: tuple[float, float, float, float] = (1.0, 1.0, 0.5, math.radians(10.0))
    hover_low: float = 1.0
    hover_high: float = 4.0
    level_low: float = 1.0
    level_high: float = 4.0
    epsilon0: float = 1.5
    epsilon: float = 2.0
    hover_dwell: float = 2.0

    def __post_init__(self) -> None:
        if not (0 < self.hover_low < self.hover_high and 0 < self.level_low < self.level_high):
            raise ValueError("guard radii need 0 < low < high (hysteresis) for hover and level")
        if not (0 < self.epsilon0 < self.epsilon):
            raise ValueError(f"need 0 < epsilon0 < epsilon, got {self.epsilon0}, {self.epsilon}")
        if len(self.scales) != 4 or any(not s > 0 for s in self.scales):
            raise ValueError(f"guard scales must be four positive numbers, got {self.scales}")


def error_norm(xi: np.ndarray, xi_ref: np.ndarray, scales: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)) -> float:
    """``‖((u - u_r)/s_u, (w - w_r)/s_w, (q - q_r)/s_q, wrap(θ - θ_r)/s_θ)‖₂`` of two Casau states.

    Args:
        xi, xi_ref: Casau states ξ (u, w [m/s], q [rad/s], θ [rad], ...); positions are not compared.
        scales: (s_u [m/s], s_w [m/s], s_q [rad/s], s_θ [rad]); ones give the SI norm of ε.
    """
    e = (
        (xi[U] - xi_ref[U]) / scales[0],
        (xi[W] - xi_ref[W]) / scales[1],
        (xi[Q] - xi_ref[Q]) / scales[2],
        wrap_angle(xi[TH] - xi_ref[TH]) / scales[3],
    )
    return math.sqrt(sum(v * v for v in e))


@dataclass(frozen=True)
class GuardPoints:
    """The states the guard balls are centred on (Casau ξ, SI): the hover and level trims and the
    starts v*(0) of the two transition references."""

    hover: np.ndarray
    level: np.ndarray
    to_level_start: np.ndarray
    to_hover_start: np.ndarray


class Automaton:
    """The mode and its switching logic: flows while the state stays in the mode's domain, jumps
    along an edge when it reaches a guard set.

    ``mode`` (None before the first step), ``history`` lists ``(time [s], mode)`` at every switch.
    """

    def __init__(self, guards: GuardConfig, points: GuardPoints):
        self.guards = guards
        self.points = points
        self.reset()

    def reset(self) -> None:
        """Back to no mode (the next :meth:`step` chooses the initial one)."""
        self.mode: str | None = None
        self.history: list[tuple[float, str]] = []
        self.entry_time = 0.0
        self._settled_since: float | None = None

    def hover_distance(self, xi: np.ndarray) -> float:
        """Scaled distance (dimensionless) of Casau's ξ (SI) to the hover trim."""
        return error_norm(xi, self.points.hover, self.guards.scales)

    def level_distance(self, xi: np.ndarray) -> float:
        """Scaled distance (dimensionless) of Casau's ξ (SI) to the level trim."""
        return error_norm(xi, self.points.level, self.guards.scales)

    def _switch(self, mode: str, time: float) -> str:
        if self.mode is not None and (self.mode, mode) not in EDGES:
            raise RuntimeError(f"internal: ({self.mode}, {mode}) is not an edge of the automaton")
        self.mode = mode
        self.history.append((time, mode))
        self.entry_time = time
        self._settled_since = None
        return mode

    def command(self, mode: str, time: float) -> str:
        """Jump to ``mode`` now, along an edge of the automaton (a supervisor's command, e.g. a
        landing law's level -> recovery); ``ValueError`` if there is no such edge."""
        if (self.mode, mode) not in EDGES:
            raise ValueError(f"the automaton has no edge ({self.mode}, {mode}); its edges are {sorted(EDGES)}")
        return self._switch(mode, time)

    def step(self, xi: np.ndarray, time: float, to_level: bool, initial: str | None = None,
             tracking_error: float | None = None) -> str | None:
        """Update the mode for the state ξ at controller time ``time`` [s]; returns the new mode on a
        jump (or the first mode), None while it flows.

        Args:
            xi: Casau's ξ (u, w [m/s], q [rad/s], θ [rad], x_c, z_c [m]).
            to_level: the automaton drives to level flight (else back to hover).
            initial: the first mode (None: hover, level or recovery from the guard balls).
            tracking_error: in transition, ‖ξ - ξ*(t)‖ in SI units (the X -> R guard, ε).
        """
        g = self.guards
        if self.mode is None:
            if initial is None:
                if self.hover_distance(xi) <= g.hover_high:
                    initial = HOVER
                elif self.level_distance(xi) <= g.level_high:
                    initial = LEVEL
                else:
                    initial = RECOVERY
            return self._switch(initial, time)
        if self.mode == RECOVERY:
            if self.hover_distance(xi) <= g.hover_low:
                return self._switch(HOVER, time)
        elif self.mode == HOVER:
            d = self.hover_distance(xi)
            if d > g.hover_high:
                return self._switch(RECOVERY, time)
            if d <= g.hover_low:
                if self._settled_since is None:
                    self._settled_since = time
            else:
                self._settled_since = None
            settled = self._settled_since is not None and time - self._settled_since >= g.hover_dwell
            if to_level and settled and error_norm(xi, self.points.to_level_start) <= g.epsilon0:
                return self._switch(TRANSITION, time)
        elif self.mode == TRANSITION:
            if tracking_error is None:
                raise ValueError("the transition mode's guard needs the tracking error")
            if tracking_error > g.epsilon:
                return self._switch(RECOVERY, time)
            if to_level and self.level_distance(xi) <= g.level_low:
                return self._switch(LEVEL, time)
            if not to_level and self.hover_distance(xi) <= g.hover_low:
                return self._switch(HOVER, time)
        elif self.mode == LEVEL:
            if self.level_distance(xi) > g.level_high:
                return self._switch(RECOVERY, time)
            if not to_level and error_norm(xi, self.points.to_hover_start) <= g.epsilon0:
                return self._switch(TRANSITION, time)
        return None
