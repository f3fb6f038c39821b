"""Airframe presets as typed data, each with its source.

All quantities are SI (kg, m, s, N, N·m) except the ``pvtol`` preset, which is Hauser's
normalised PVTOL (m = 1, I = 1, g = 1, dimensionless time) as used by Consolini et al.
Positions along the body are measured on the body x axis (nose positive) from the centre of mass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from tailsitter.envs.checks import positive
from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.actuators import IDEAL, Actuators
from tailsitter.envs.physics.aero import CASAU_NACA0025, NACA0021_RE160K, CoefficientModel


@dataclass(frozen=True)
class FlightEnvelope:
    """Leaving it terminates the episode; an episode cannot start outside it.

    Attributes:
        max_speed: CoM speed [m/s].
        max_altitude: z [m].
        max_pitch_rate: |q| [rad/s].
        max_distance: |x| from the origin [m].
    """

    max_speed: float
    max_altitude: float
    max_pitch_rate: float
    max_distance: float = 1e5

    def __post_init__(self) -> None:
        for name, unit in (("max_speed", "m/s"), ("max_altitude", "m"), ("max_pitch_rate", "rad/s"),
                           ("max_distance", "m")):
            object.__setattr__(self, name, positive(f"FlightEnvelope.{name}", getattr(self, name), unit))

    def contains(self, x, z, vx, vz, q):
        """Whether the state is inside (speed, altitude, pitch rate, distance): a bool for floats,
        a bool array for arrays of N states (x, z [m], vx, vz [m/s], q [rad/s])."""
        return (
            (vx * vx + vz * vz <= self.max_speed * self.max_speed)
            & (z <= self.max_altitude)
            & (abs(q) <= self.max_pitch_rate)
            & (abs(x) <= self.max_distance)
        )


@dataclass(frozen=True)
class TransitionProfile:
    """The hover-to-level-flight manoeuvre an airframe flies by default (the Transition task's reference).

    Attributes:
        target_speed: horizontal speed to reach [m/s].
        ramp_acceleration: the reference's constant acceleration up to it [m/s²].
        duration: the episode [s].
        altitude: the start (and held) altitude [m].
    """

    target_speed: float
    ramp_acceleration: float
    duration: float
    altitude: float

    def __post_init__(self) -> None:
        for name, unit in (("target_speed", "m/s"), ("ramp_acceleration", "m/s²"), ("duration", "s"),
                           ("altitude", "m")):
            object.__setattr__(self, name, positive(f"TransitionProfile.{name}", getattr(self, name), unit))


@dataclass(frozen=True)
class LiftingSurface:
    """One lifting surface; its force acts at its aerodynamic centre.

    Attributes:
        name: label used in ``info`` and logs.
        area: planform area [m²].
        x_ac: aerodynamic centre on the body x axis, from the centre of mass [m] (nose positive).
        coefficients: c_L, c_D model of α.
        slipstream_area: part of the area washed by the propeller slipstream [m²] (Casau (4)).
    """

    name: str
    area: float
    x_ac: float
    coefficients: CoefficientModel
    slipstream_area: float = 0.0

    def __post_init__(self) -> None:
        if not (self.area > 0 and math.isfinite(self.area)):
            raise ValueError(f"surface {self.name!r}: area must be a positive finite number of m², got {self.area}")
        if not (0 <= self.slipstream_area <= self.area):
            raise ValueError(
                f"surface {self.name!r}: slipstream_area must be in [0, area={self.area}] m², got {self.slipstream_area}"
            )
        if not math.isfinite(self.x_ac):
            raise ValueError(f"surface {self.name!r}: x_ac must be finite, got {self.x_ac}")
        native_aero.native_model(self.coefficients)  # only compiled models fly (ValueError otherwise)


@dataclass(frozen=True)
class ElevatorSurface:
    """An elevator on one lifting surface (Casau (4)): the pitch action is its deflection.

    A deflection δ [rad], positive nose-up (trailing edge up), turns that surface's section by
    -τ_e δ in its local free stream (α' = α - τ_e δ) and in the propeller slipstream on its washed
    area (u_p² = T / (ρ A_p), along the body axis); its moment vanishes with the air.

    Attributes:
        surface: name of the lifting surface that carries it.
        effectiveness: τ_e = dα/dδ_e [-] (> 0).
        max_deflection: |δ| bound [rad] (the action's bound).
        source: where the numbers come from.
    """

    surface: str
    effectiveness: float
    max_deflection: float
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.effectiveness, (int, float)) and 0 < self.effectiveness <= 1.0):
            raise ValueError(f"ElevatorSurface.effectiveness must be in (0, 1], got {self.effectiveness!r}")
        if not (isinstance(self.max_deflection, (int, float)) and 0 < self.max_deflection <= math.pi / 2):
            raise ValueError(f"ElevatorSurface.max_deflection must be in (0, pi/2] rad, got {self.max_deflection!r}")


@dataclass(frozen=True)
class Geometry:
    """Visual dimensions only (no effect on the dynamics) [m]."""

    fuselage_length: float
    fuselage_radius: float
    wing_span: float
    wing_chord: float
    tail_span: float
    tail_chord: float
    tail_x: float
    propeller_radius: float
    nose_x: float


@dataclass(frozen=True)
class Airframe:
    """A planar tail-sitter.

    Attributes:
        name, source: preset name and where its numbers come from.
        mass [kg], inertia_yy [kg·m²]: compiled into the MuJoCo body exactly.
        gravity [m/s²], air_density [kg/m³].
        surfaces: lifting surfaces (empty: no aerodynamics).
        thrust_min, thrust_max [N]; torque_max [N·m] (torque bounds are ±torque_max). A negative
            thrust_min is reversible thrust (Hauser's u1 is signed); real presets have 0.
        propeller_disk_area [m²]: for the slipstream speed ``u_p = sqrt(T / (ρ A_p))`` (Casau (5)).
        torque_force_coupling [1/m]: Hauser's ε; a pitch torque τ also pushes the body with
            ``ε τ`` along ``-b`` (body z), as in Consolini et al. (1). Zero for real aircraft.
        touchdown_speed [m/s]: ground contact faster than this is a crash.
        envelope: the flight envelope (leaving it ends the episode).
        transition: the Transition task's default manoeuvre (None: the airframe has none).
        normalised_units: the quantities are Hauser's normalised units (m = 1, I = 1, g = 1,
            dimensionless time), not SI; viewers and reports label them so.
        elevator: ``None`` (the pitch action is a torque [N·m], Casau's "torque as input") or an
            :class:`ElevatorSurface` (the pitch action is its deflection [rad]).
        actuators: thrust and pitch-input dynamics (:mod:`tailsitter.envs.physics.actuators`);
            every preset's is the ideal actuator (the papers'), ``typical_actuators(name)`` our
            typical values.
    """

    name: str
    source: str
    mass: float
    inertia_yy: float
    gravity: float
    air_density: float
    surfaces: tuple[LiftingSurface, ...]
    thrust_min: float
    thrust_max: float
    torque_max: float
    geometry: Geometry
    propeller_disk_area: float | None = None
    torque_force_coupling: float = 0.0
    touchdown_speed: float = 2.0
    envelope: FlightEnvelope = FlightEnvelope(max_speed=60.0, max_altitude=2000.0, max_pitch_rate=60.0)
    transition: TransitionProfile | None = None
    normalised_units: bool = False
    actuators: Actuators = IDEAL
    elevator: ElevatorSurface | None = None
    notes: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for name in ("mass", "inertia_yy", "gravity", "thrust_max", "torque_max", "touchdown_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"airframe {self.name!r}: {name} must be positive and finite, got {value}")
        if not (math.isfinite(self.air_density) and self.air_density >= 0):
            raise ValueError(f"airframe {self.name!r}: air_density must be >= 0, got {self.air_density}")
        if not (math.isfinite(self.thrust_min) and self.thrust_min < self.thrust_max):
            raise ValueError(
                f"airframe {self.name!r}: need a finite thrust_min < thrust_max, got {self.thrust_min}, {self.thrust_max}"
            )
        if any(s.slipstream_area > 0 for s in self.surfaces) and not self.propeller_disk_area:
            raise ValueError(f"airframe {self.name!r}: a slipstream area needs propeller_disk_area > 0")
        if not math.isfinite(self.torque_force_coupling):
            raise ValueError(f"airframe {self.name!r}: torque_force_coupling must be finite")
        if self.elevator is not None:
            if not isinstance(self.elevator, ElevatorSurface):
                raise ValueError(f"airframe {self.name!r}: elevator must be None or an ElevatorSurface")
            if self.elevator.surface not in [s.name for s in self.surfaces]:
                raise ValueError(f"airframe {self.name!r}: no lifting surface {self.elevator.surface!r} for the "
                                 f"elevator; surfaces: {[s.name for s in self.surfaces]}")
        if not isinstance(self.actuators, Actuators):
            raise ValueError(f"airframe {self.name!r}: actuators must be an Actuators, got {self.actuators!r}")
        if not isinstance(self.envelope, FlightEnvelope):
            raise ValueError(f"airframe {self.name!r}: envelope must be a FlightEnvelope, got {self.envelope!r}")
        self.native_params()  # the compiled aerodynamics accept it (ValueError otherwise)

    def native_params(self) -> np.ndarray:
        """The compiled aerodynamics' parameter array of this airframe (``native_aero.pack_params``)."""
        return native_aero.pack_params(
            self.air_density, self.propeller_disk_area or 0.0, self.torque_force_coupling,
            [(s.area, s.x_ac, s.slipstream_area, native_aero.native_model(s.coefficients)) for s in self.surfaces],
            what=f"airframe {self.name!r}", elevator=self.elevator_index,
            elevator_effectiveness=self.elevator.effectiveness if self.elevator else 0.0)

    @property
    def elevator_index(self) -> int:
        """Index of the surface carrying the elevator, or -1 (the pitch action is a torque)."""
        if self.elevator is None:
            return -1
        return [s.name for s in self.surfaces].index(self.elevator.surface)

    @property
    def pitch_input_max(self) -> float:
        """Bound of the pitch action: ``torque_max`` [N·m], or the elevator's deflection [rad]."""
        return self.torque_max if self.elevator is None else float(self.elevator.max_deflection)

    def with_surface_elevator(self, elevator: ElevatorSurface | None = None) -> Airframe:
        """A copy whose pitch action is an elevator's deflection (``elevator``, default the preset's
        :data:`ELEVATORS` entry); ``ValueError`` for an airframe without one."""
        if elevator is None:
            try:
                elevator = ELEVATORS[self.name]
            except KeyError:
                raise ValueError(f"airframe {self.name!r} has no elevator surface; presets with one: "
                                 f"{sorted(ELEVATORS)} (or give an ElevatorSurface)") from None
        return replace(self, elevator=elevator)

    @property
    def weight(self) -> float:
        """m g [N]."""
        return self.mass * self.gravity

    def with_changes(self, **changes) -> Airframe:
        """A copy with some fields replaced (e.g. for model-mismatch sweeps)."""
        return replace(self, **changes)

    def with_aero_scale(self, scale: float) -> Airframe:
        """A copy whose every aerodynamic force (lift, drag, slipstream drag) is ``scale`` times this one's.

        Force is proportional to a surface's area and the slipstream drag to its washed area, so
        both are scaled; the coefficient models are unchanged.
        """
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"aero scale must be a positive finite number, got {scale!r}")
        surfaces = tuple(
            replace(s, area=s.area * scale, slipstream_area=s.slipstream_area * scale) for s in self.surfaces
        )
        return replace(self, surfaces=surfaces)


PUCCI = Airframe(
    name="pucci",
    source="Pucci et al., Section V: m = 10 kg, Σ = 1 m², ρ = 1.292 kg/m³, NACA 0021 at Re = 160e3 (23), "
    "point-mass aerodynamics at the CoM, thrust along the zero-lift line (δ = 0).",
    mass=10.0,
    inertia_yy=1.0,
    gravity=9.81,
    air_density=1.292,
    surfaces=(LiftingSurface("wing", area=1.0, x_ac=0.0, coefficients=NACA0021_RE160K),),
    thrust_min=0.0,
    thrust_max=3.0 * 10.0 * 9.81,
    torque_max=500.0,
    geometry=Geometry(
        fuselage_length=1.6, fuselage_radius=0.09, wing_span=2.2, wing_chord=0.455,
        tail_span=0.8, tail_chord=0.2, tail_x=-0.7, propeller_radius=0.35, nose_x=0.8,
    ),
    touchdown_speed=2.0,
    envelope=FlightEnvelope(max_speed=60.0, max_altitude=2000.0, max_pitch_rate=60.0),
    # Pucci Section V-A (35): a horizontal ramp of 2 m/s² to 20 m/s, then cruise.
    transition=TransitionProfile(target_speed=20.0, ramp_acceleration=2.0, duration=20.0, altitude=100.0),
    notes="Pucci gives no inertia, thrust or torque limits: I_yy = 1 kg·m² (a 10 kg, 2.2 m span airframe), "
    "thrust up to 3 m g, and ±500 N·m: the inner rate loop following the ~12 rad/s pitch-rate burst that the "
    "thrust-direction controller commands when the equilibrium orientation jumps needs ~300 N·m (measured; "
    "±200 never settles).",
)

CASAU = Airframe(
    name="casau",
    source="Casau et al., Section VII-A: m = 1.64 kg, I_yy = 0.08 kg·m², A_w = 0.29 m², b = 1.07 m, "
    "ρ = 1.225 kg/m³, g = 9.81, x_ac,hs = -0.56 m, A_hs = 0.0575 m², A_p = 0.0415 m², A_p,hs = 0.0155 m²; "
    "lift/drag: Beard & McLain blend with the constants of Fig. 11 (NACA 0025, Re = 80e3).",
    mass=1.64,
    inertia_yy=0.08,
    gravity=9.81,
    air_density=1.225,
    surfaces=(
        LiftingSurface("wing", area=0.29, x_ac=0.0, coefficients=CASAU_NACA0025),
        LiftingSurface(
            "stabiliser", area=0.0575, x_ac=-0.56, coefficients=CASAU_NACA0025, slipstream_area=0.0155
        ),
    ),
    thrust_min=0.0,
    thrust_max=2.5 * 1.64 * 9.81,
    torque_max=4.0,
    propeller_disk_area=0.0415,
    geometry=Geometry(
        fuselage_length=1.0, fuselage_radius=0.045, wing_span=1.07, wing_chord=0.271,
        tail_span=0.4, tail_chord=0.144, tail_x=-0.56, propeller_radius=0.115, nose_x=0.35,
    ),
    touchdown_speed=1.5,
    envelope=FlightEnvelope(max_speed=40.0, max_altitude=1000.0, max_pitch_rate=60.0),
    # to the level trim speed of our casau model at θ = 10° (13.2 m/s: u = 13.02, w = 2.30 m/s); 45 s:
    # Casau's Fig. 7 manoeuvre climbs ~26 m and its level regulator glides back at ~1 m/s (level
    # flight from t = 31 s), so no 15 s episode could end within the task's altitude tolerance
    transition=TransitionProfile(target_speed=13.2, ramp_acceleration=3.0, duration=45.0, altitude=50.0),
    notes="The wing's aerodynamic centre is at the CoM (Casau puts the aerodynamic moment on the tail only). "
    "The pitch-torque action is the elevator moment (Casau's 'torque as input'); the stabiliser's own lift "
    "and drag at α act at x_ac,hs with their moment. Thrust up to 2.5 m g and ±4 N·m are our choices: the level trim alone needs 1.47 N·m "
    "against the stabiliser's nose-down moment, and Casau's recovery from θ0 = -3π/4 needs ~3.3 N·m (with 2 N·m "
    "it locks into fast flight and leaves the envelope).",
)

PVTOL = Airframe(
    name="pvtol",
    source="Consolini et al. (1), Hauser's normalised PVTOL: m = 1, I = 1 (μ = 1), g = 1, ε = 1 (μ/ε = 1 as in "
    "their Section 5); no aerodynamics.",
    mass=1.0,
    inertia_yy=1.0,
    gravity=1.0,
    air_density=0.0,
    surfaces=(),
    thrust_min=-40.0,
    thrust_max=120.0,
    torque_max=120.0,
    torque_force_coupling=1.0,
    geometry=Geometry(
        fuselage_length=0.25, fuselage_radius=0.05, wing_span=0.8, wing_chord=0.12,
        tail_span=0.0, tail_chord=0.0, tail_x=0.0, propeller_radius=0.12, nose_x=0.12,
    ),
    touchdown_speed=0.5,
    envelope=FlightEnvelope(max_speed=20.0, max_altitude=200.0, max_pitch_rate=60.0, max_distance=1e4),
    normalised_units=True,
    notes="Normalised units throughout (g = 1). Thrust is reversible: Consolini's virtual constraint needs "
    "u1 down to about -24 on the Cassini oval (roll up to 143°) and up to 86 on the spline, torque up to "
    "~99 (measured); the bounds [-40, 120] and ±120 leave margin.",
)

ELEVATORS: dict[str, ElevatorSurface] = {
    "casau": ElevatorSurface(
        "stabiliser", effectiveness=0.55, max_deflection=math.radians(25.0),
        source="Casau (4) leaves dα/dδ_e open: τ_e = 0.55 is thin-airfoil flap theory for an elevator of 35 % of "
        "the stabiliser's chord (0.71) times the usual empirical 0.8; ±25° is a common model-aircraft elevator throw. "
        "The section keeps the stabiliser's coefficients (NACA 0025, Beard–McLain)."),
}
"""The surface elevator of each preset that has a tail (``elevator="surface"``)."""

AIRFRAMES: dict[str, Airframe] = {a.name: a for a in (PUCCI, CASAU, PVTOL)}


def get_airframe(airframe: str | Airframe) -> Airframe:
    """Look up a preset by name (``pucci``, ``casau``, ``pvtol``) or pass an :class:`Airframe` through."""
    if isinstance(airframe, Airframe):
        return airframe
    try:
        return AIRFRAMES[airframe]
    except (KeyError, TypeError):
        raise ValueError(f"unknown airframe {airframe!r}; expected one of {sorted(AIRFRAMES)} or an Airframe") from None
