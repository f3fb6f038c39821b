"""The MuJoCo adapter: one aircraft, its wind, and ``mj_step`` over a control period.

The aerodynamics run compiled inside MuJoCo's step (the engine plugin ``tailsitter.aero``,
``envs/physics/native/``), at every integrator stage: one ``mujoco.mj_step(model, data, frame_skip)``
per control step, no Python per substep. Python writes the inputs between control steps (thrust
and torque into ``userdata``; the wind into the plugin's state) and reads the outputs after (state,
the peak CoM speed in ground contact, and the aerodynamic state the plugin computed at the
final state).

Wind (:class:`tailsitter.envs.wind.PluginWind`): constants and one-cosine gusts are exact
functions of time in the compiled code; the sampled part (Dryden turbulence) is evaluated once
per control step and interpolated linearly across the step (``turbulence="linear"``, default)
or held (``"hold"``).

Frames: :mod:`tailsitter.envs.frames`. Units SI.
"""

from __future__ import annotations

import math
import warnings

import mujoco
import numpy as np

from tailsitter.envs.frames import State, wrap_angle
from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.actuators import Actuators, write_actuators
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.physics.model import build_model
from tailsitter.envs.physics.native_aero import Slots
from tailsitter.envs.physics.wrench import SurfaceState, surface_states
from tailsitter.envs.wind import PluginWind, WindModel

STATE_KEYS = ("x", "z", "theta", "vx", "vz", "q")

TURBULENCE_MODES = ("linear", "hold")

_BAD_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)

SurfaceForces = SurfaceState  # the name the viewers use

_MAX_VALUE = 1e10
"""|qpos|, |qvel| above this count as diverged (MuJoCo's mjMAXVAL)."""
_CONTACT_SPEED, _OUTPUTS_AT = Slots.CONTACT_SPEED, Slots.OUTPUTS_AT  # ints: the per-step slots
_OUT_ACTUATORS = Slots.OUT_ACTUATORS


def frame_skip_for(control_dt: float, physics_dt: float) -> int:
    """Substeps per control step; ``ValueError`` unless control_dt is an integer multiple of physics_dt."""
    ratio = control_dt / physics_dt
    frame_skip = int(round(ratio))
    if frame_skip < 1 or abs(ratio - frame_skip) > 1e-9 * max(1.0, ratio):
        raise ValueError(f"control_dt ({control_dt} s) must be an integer multiple of physics_dt ({physics_dt} s)")
    return frame_skip


class Simulator:
    """One tail-sitter in MuJoCo, stepped ``frame_skip`` substeps of ``physics_dt`` per control step.

    Args:
        airframe: the aircraft.
        wind: a :class:`tailsitter.envs.wind.WindModel`.
        physics_dt: MuJoCo timestep [s].
        control_dt: control period [s]; an integer multiple of ``physics_dt``.
        integrator: MuJoCo integrator (``"RK4"``, ``"Euler"``, ``"implicitfast"``, ``"implicit"``).
        turbulence: ``"linear"`` or ``"hold"``: the sampled wind between control steps.
    """

    def __init__(self, airframe: Airframe, wind: WindModel, physics_dt: float, control_dt: float,
                 integrator: str = "RK4", turbulence: str = "linear"):
        if isinstance(control_dt, bool) or not isinstance(control_dt, (int, float)) or not (
            math.isfinite(control_dt) and control_dt > 0
        ):
            raise ValueError(f"control_dt must be a positive number of seconds, got {control_dt!r}")
        if turbulence not in TURBULENCE_MODES:
            raise ValueError(f"turbulence must be one of {TURBULENCE_MODES}, got {turbulence!r}")
        if not isinstance(wind, WindModel):
            raise ValueError(f"wind must be a WindModel, got {wind!r}")
        self.model = build_model(airframe, physics_dt, integrator)
        self.frame_skip = frame_skip_for(control_dt, physics_dt)
        self.airframe = airframe
        self.wind = wind
        self.physics_dt = float(physics_dt)
        self.control_dt = self.frame_skip * self.physics_dt
        self.integrator = integrator
        self.turbulence = turbulence
        self.data = mujoco.MjData(self.model)
        self._bind_views()
        self._plugin_wind: PluginWind = wind.plugin_wind().limit_gusts(native_aero.MAX_GUSTS)
        self._sampled = bool(self._plugin_wind.sampled)
        self._next_sample = (0.0, 0.0)
        self._outputs = slice(Slots.OUT_WIND.start, Slots.OUT_MAIN_SURFACE.stop)
        self._has_surfaces = bool(airframe.surfaces)
        self._thrust = 0.0
        self._torque = 0.0
        self._aero_scale = 1.0
        self._wind_offset = (0.0, 0.0)
        self._actuators = airframe.actuators

    _VIEWS = ("_ps", "_qpos", "_qvel", "_inputs", "_warnings", "_ps_mv", "_inputs_mv", "_qpos_mv", "_qvel_mv")

    def __getstate__(self) -> dict:
        """Pickle and deepcopy without the cached views (rebuilt on the copy's own MjData)."""
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_views()

    def _bind_views(self) -> None:
        """Cached views into ``self.data`` (rebuilt after a copy or unpickling)."""
        data = self.data
        adr = self.model.plugin_stateadr[self.model.body_plugin[self.model.body("aircraft").id]]
        self._ps = data.plugin_state[adr : adr + native_aero.STATE_SIZE]
        self._qpos = data.qpos
        self._qvel = data.qvel
        self._inputs = data.userdata  # (thrust [N], pitch torque [N·m]), applied by the plugin
        self._warnings = tuple(data.warning[w] for w in _BAD_WARNINGS)
        # the same memory as memoryviews: a float read or written through one costs a tenth of a
        # numpy scalar access (the per-step path)
        self._ps_mv, self._inputs_mv = memoryview(self._ps), memoryview(self._inputs)
        self._qpos_mv, self._qvel_mv = memoryview(self._qpos), memoryview(self._qvel)

    # --- state -----------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return self.data.time

    @property
    def state(self) -> dict[str, float]:
        """True state ``x, z, theta, vx, vz, q`` (SI, project frame; θ wrapped to [-π, π))."""
        return self.state_tuple()._asdict()

    def state_tuple(self) -> State:
        """The true :class:`State`, θ wrapped to [-π, π)."""
        x, z, th = self._qpos_mv.tolist()
        vx, vz, q = self._qvel_mv.tolist()
        return State(x, z, wrap_angle(th), vx, vz, q)

    @property
    def plugin_state(self) -> np.ndarray:
        """The aircraft's slots of ``data.plugin_state`` (a live view; layout: :class:`Slots`)."""
        return self._ps

    @staticmethod
    def check_state(state: dict[str, float]) -> tuple[float, ...]:
        """``state`` as 6 finite floats in :data:`STATE_KEYS` order; ``ValueError`` otherwise."""
        values = []
        for key in STATE_KEYS:
            value = state[key]
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ValueError(f"initial state {key!r} must be a real number, got {value!r}")
            values.append(float(value))
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"initial state must be finite, got {dict(zip(STATE_KEYS, values))}")
        return tuple(values)

    def vary(self, mass: float, inertia_yy: float, aero_scale: float = 1.0,
             wind_offset: tuple[float, float] = (0.0, 0.0), actuators: Actuators | None = None) -> None:
        """The aircraft of the next episodes: mass [kg], pitch inertia [kg·m²] (MuJoCo's constants
        follow, as :meth:`tailsitter.envs.physics.fleet.Fleet.set_mass` does for a fleet's
        aircraft), a factor on every aerodynamic force, a steady wind [m/s] added to the wind
        model's and the actuators (``None``: the airframe's) (per-aircraft randomisation,
        :mod:`tailsitter.envs.randomization`). Applied at :meth:`reset`."""
        self._actuators = self.airframe.actuators if actuators is None else actuators
        body = self.model.body("aircraft").id
        if self.model.body_mass[body] != mass or self.model.body_inertia[body][1] != inertia_yy:
            self.model.body_mass[body] = mass
            self.model.body_inertia[body] = inertia_yy
            mujoco.mj_setConst(self.model, self.data)
        self._aero_scale = float(aero_scale)
        self._wind_offset = (float(wind_offset[0]), float(wind_offset[1]))

    def reset(self, state: dict[str, float], rng: np.random.Generator) -> None:
        """Start from exactly ``state`` at t = 0, with the wind reset from ``rng`` (and the
        aircraft :meth:`vary` set, nominal by default)."""
        x, z, th, vx, vz, q = self.check_state(state)
        model, data = self.model, self.data
        mujoco.mj_resetData(model, data)
        # MuJoCo prints a warning (and writes MUJOCO_LOG.TXT) the first time a counter moves; primed
        # at 1, these counters move silently and step() reports them through Python's warnings.
        for w in self._warnings:
            w.number = 1
        self._qpos[:] = (x, z, th)
        self._qvel[:] = (vx, vz, q)
        self.wind.reset(rng)
        self._thrust = self._torque = 0.0
        self._inputs[:] = 0.0
        self._write_wind()
        self._ps[Slots.AERO_SCALE] = self._aero_scale
        if not self._actuators.ideal:  # the ideal actuator's slots are the reset's zeros
            write_actuators(self._ps, self._actuators.slots())
        mujoco.mj_forward(model, data)  # the plugin's outputs at the initial state
        self._ps[Slots.CONTACT_SPEED] = 0.0

    def _write_wind(self) -> None:
        """The wind's constant part, gusts and first sampled window into the plugin state."""
        ps, wind = self._ps, self._plugin_wind
        ps[Slots.WIND] = (wind.constant[0] + self._wind_offset[0], wind.constant[1] + self._wind_offset[1])
        ps[Slots.NGUST] = len(wind.gusts)
        for g, gust in enumerate(wind.gusts):
            ps[native_aero.gust_slots(g)] = gust.plugin_row
        self._sample_window(first=True)

    def _sampled_wind(self, t: float) -> tuple[float, float]:
        sampled = self._plugin_wind.sampled
        x, z = self._qpos[:2].tolist()
        if len(sampled) == 1:
            return sampled[0].velocity(t, x, z)
        wx = wz = 0.0
        for model in sampled:
            a, b = model.velocity(t, x, z)
            wx += a
            wz += b
        return wx, wz

    def _sample_window(self, first: bool = False) -> None:
        """The sampled wind over the next control step: from its value now to its value at the
        step's end (``linear``), or its value now throughout (``hold``)."""
        if not self._plugin_wind.sampled:
            return
        ps, t = self._ps, self.data.time
        x0, z0 = self._sampled_wind(t) if first else self._next_sample
        t1 = t + self.control_dt
        x1, z1 = self._next_sample = self._sampled_wind(t1)
        if self.turbulence == "hold":
            x1, z1 = x0, z0
        i = Slots.TURBULENCE_T.start
        ps[i] = t
        ps[i + 1] = t1
        i = Slots.TURBULENCE_0.start
        ps[i] = x0
        ps[i + 1] = z0
        i = Slots.TURBULENCE_1.start
        ps[i] = x1
        ps[i + 1] = z1

    # --- stepping --------------------------------------------------------------------------

    def step(self, thrust: float, torque: float) -> bool:
        """Advance one control period with ``thrust`` [N] and ``torque`` [N·m] held.

        Returns False when the state diverged: a non-finite ``qpos``/``qvel`` or one beyond 1e10
        (MuJoCo's mjMAXVAL; the rule of :meth:`tailsitter.envs.physics.fleet.Fleet.step`),
        reported as a Python ``RuntimeWarning`` with MuJoCo's own message when it gave one. The
        state is then not meaningful (MuJoCo's auto-reset is disabled, so time keeps running and
        the state is whatever diverged). MuJoCo's warning counters count from 1 after a reset, so
        it prints nothing and writes no ``MUJOCO_LOG.TXT``.
        """
        self._thrust, self._torque = thrust, torque
        inputs, ps = self._inputs_mv, self._ps_mv
        inputs[0] = thrust
        inputs[1] = torque
        ps[_CONTACT_SPEED] = 0.0
        ps[_OUTPUTS_AT] = self.data.time + self.control_dt  # the plugin's outputs: at the end
        mujoco.mj_step(self.model, self.data, self.frame_skip)
        x, z, th = self._qpos_mv.tolist()
        vx, vz, q = self._qvel_mv.tolist()
        if not (abs(x) <= _MAX_VALUE and abs(z) <= _MAX_VALUE and abs(th) <= _MAX_VALUE and abs(vx) <= _MAX_VALUE
                and abs(vz) <= _MAX_VALUE and abs(q) <= _MAX_VALUE):  # NaN fails every comparison
            self._warn_divergence()
            return False
        if self._sampled:
            self._sample_window()
        return True

    def _warn_divergence(self) -> None:
        for kind, w in zip(_BAD_WARNINGS, self._warnings):
            if w.number > 1:
                warnings.warn(
                    f"MuJoCo: {mujoco.mju_warningText(kind, w.lastinfo)} Time = {self.data.time:.4f}.",
                    RuntimeWarning,
                    stacklevel=3,
                )
                return
        warnings.warn(f"tailsitter: the state diverged (non-finite or beyond {_MAX_VALUE:g}) at t = "
                      f"{self.data.time:.4f} s", RuntimeWarning, stacklevel=3)

    # --- what the last step computed -------------------------------------------------------

    @property
    def contact_speed(self) -> float:
        """Highest CoM speed [m/s] at any force evaluation in ground contact during the last step (0: none)."""
        return self._ps_mv[_CONTACT_SPEED]

    def raw_outputs(self) -> list[float]:
        """What the plugin computed at the current state, as floats: wind (wx, wz) [m/s], the
        aerodynamic wrench (F_x, F_z [N], M [N·m]) and the main wing's (alpha [rad], airspeed
        [m/s], lift (x, z), drag (x, z) [N]) (zeros without surfaces)."""
        return self._ps_mv[self._outputs].tolist()

    def wind_velocity(self) -> tuple[float, float]:
        """Wind at the aircraft now [m/s] (world), as the aerodynamics see it."""
        wx, wz = self._ps[Slots.OUT_WIND].tolist()
        return wx, wz

    def outputs(self) -> tuple[tuple[float, float], float, float, float, float]:
        """What the plugin computed at the current state, in one read: ``(wind (wx, wz) [m/s],
        main wing's alpha [rad], airspeed [m/s], |lift| [N], |drag| [N])`` (zeros without surfaces)."""
        wx, wz, _, _, _, alpha, speed, lx, lz, dx, dz = self._ps[self._outputs].tolist()
        if not self._has_surfaces:
            return (wx, wz), 0.0, 0.0, 0.0, 0.0
        return (wx, wz), alpha, speed, math.sqrt(lx * lx + lz * lz), math.sqrt(dx * dx + dz * dz)

    def aero_wrench(self) -> tuple[float, float, float]:
        """Aerodynamic force (F_x, F_z) [N] (world) and nose-up moment [N·m] about the CoM, now."""
        fx, fz, m = self._ps[Slots.OUT_WRENCH].tolist()
        return fx, fz, m

    def surface_forces(self, count: int | None = None) -> list[SurfaceState]:
        """Lift and drag of each surface (or of the first ``count``) at the current state, as the
        plugin computed them at the end of the last step (or at reset)."""
        n = len(self.airframe.surfaces) if count is None else min(count, len(self.airframe.surfaces))
        stride = native_aero.SURFACE_OUT_STRIDE
        start = Slots.OUT_SURFACE
        per_surface = self._ps[start : start + stride * n].reshape(n, stride)
        return surface_states(self.airframe, self.state_tuple(), per_surface)

    def wing(self) -> tuple[float, float, float, float]:
        """Main wing now: ``(alpha [rad], airspeed [m/s], |lift| [N], |drag| [N])`` (zeros without surfaces)."""
        if not self.airframe.surfaces:
            return 0.0, 0.0, 0.0, 0.0
        alpha, speed, lx, lz, dx, dz = self._ps[Slots.OUT_MAIN_SURFACE].tolist()
        return alpha, speed, math.hypot(lx, lz), math.hypot(dx, dz)

    @property
    def in_contact(self) -> bool:
        """True when the aircraft touches the ground."""
        return self.data.ncon > 0

    def actuator_outputs(self) -> tuple[float, float]:
        """What the actuators apply now: thrust [N] and the pitch input (torque [N·m], or a surface
        elevator's deflection [rad]); the command itself with ideal actuators."""
        thrust, pitch = self._ps_mv[_OUT_ACTUATORS].tolist()
        return thrust, pitch

    @property
    def actuators(self) -> Actuators:
        """The actuators of this episode (the airframe's, or those :meth:`vary` set)."""
        return self._actuators

    @property
    def applied_thrust(self) -> float:
        """Thrust of the last step [N]."""
        return self._thrust

    @property
    def applied_torque(self) -> float:
        """Pitch torque of the last step [N·m]."""
        return self._torque
