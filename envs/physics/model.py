"""Build the MuJoCo model of an airframe from the one MJCF template in ``assets/``.

``mujoco.MjSpec`` sets the mass and inertia of the aircraft body exactly to the preset's, the
gravity, the integrator and physics timestep, the torque-force coupling, attaches the compiled
aerodynamics (the engine plugin ``tailsitter.aero``, configured with the airframe's parameters)
to the aircraft body, and adds the visual and collision geometry (fuselage, wing, stabiliser,
fin, propeller) scaled from :class:`Geometry`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from importlib import resources

import mujoco
import numpy as np

from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.airframes import Airframe

TEMPLATE = "tailsitter.xml"

INTEGRATORS = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
}
"""MuJoCo integrators by name (MJCF spelling)."""


def template_xml() -> str:
    """The MJCF template shipped in ``tailsitter.assets``."""
    return resources.files("tailsitter.assets").joinpath(TEMPLATE).read_text()


def _add_geom(body, name, gtype, size, pos, material, collide, euler=None, fromto=None):
    geom = body.add_geom()
    geom.name = name
    geom.type = gtype
    geom.size = size
    if fromto is not None:
        geom.fromto = fromto
    else:
        geom.pos = pos
    if euler is not None:
        geom.alt.euler = euler
    geom.material = material
    geom.contype = 1 if collide else 0
    geom.conaffinity = 0
    geom.group = 0 if collide else 1
    return geom


def attach_aerodynamics(spec: mujoco.MjSpec, body: mujoco.MjsBody, airframe: Airframe, userdata: int = 0) -> mujoco.MjsPlugin:
    """Attach an instance of the compiled aerodynamics plugin, configured for ``airframe``, to ``body``.

    The aircraft's thrust [N] and pitch torque [N·m] are ``data.userdata[userdata]`` and
    ``data.userdata[userdata + 1]``; the plugin applies them with the aerodynamic wrench.
    ``ValueError`` for a ``userdata`` that is not a non-negative integer; that both entries fit in
    ``nuserdata`` is checked by the plugin when the model compiles (README: the plugin's attributes).
    """
    if isinstance(userdata, bool) or not isinstance(userdata, (int, np.integer)) or not 0 <= userdata < 2**31 - 2:
        raise ValueError(f"userdata must be a non-negative integer index into data.userdata, got {userdata!r}")
    spec.activate_plugin(native_aero.PLUGIN_NAME)  # idempotent
    plugin = spec.add_plugin(name=f"aero_{body.name}", plugin_name=native_aero.PLUGIN_NAME, active=True)
    plugin.config = {
        "params": native_aero.params_text(airframe.native_params()),
        "userdata": str(int(userdata)),
    }
    body.plugin = plugin
    body.plugin.active = True
    return plugin


def _check_options(physics_dt, integrator) -> None:
    if isinstance(physics_dt, bool) or not isinstance(physics_dt, (int, float)) or not (
        math.isfinite(physics_dt) and physics_dt > 0
    ):
        raise ValueError(f"physics_dt must be a positive number of seconds, got {physics_dt!r}")
    if integrator not in INTEGRATORS:
        raise ValueError(f"unknown integrator {integrator!r}; expected one of {sorted(INTEGRATORS)}")


def _world(physics_dt: float, integrator: str, gravity: float) -> mujoco.MjSpec:
    """The template's world with the physics options set."""
    _check_options(physics_dt, integrator)
    spec = mujoco.MjSpec.from_string(template_xml())
    spec.option.timestep = physics_dt
    spec.option.integrator = INTEGRATORS[integrator]
    # No silent reset to qpos0 on a bad state: the simulator detects the divergence itself (from
    # MuJoCo's warning counters) and the env ends the episode, with time and state untouched.
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    spec.option.gravity = [0.0, 0.0, -gravity]
    return spec


def _dress(spec: mujoco.MjSpec, body: mujoco.MjsBody, airframe: Airframe, userdata: int, visual: bool) -> None:
    """Mass, inertia, collision geometry (and, with ``visual``, the visual geometry) and the
    aerodynamics plugin of one aircraft body. The collision geoms come first, in a fixed order."""
    body.mass = airframe.mass
    body.inertia = [airframe.inertia_yy, airframe.inertia_yy, airframe.inertia_yy]
    body.ipos = [0.0, 0.0, 0.0]
    body.explicitinertial = True
    g = airframe.geometry
    gtype = mujoco.mjtGeom
    half = g.fuselage_length / 2
    fus_front = g.nose_x
    fus_back = g.nose_x - g.fuselage_length
    prefix = "" if body.name == "aircraft" else f"{body.name}_"
    _add_geom(body, f"{prefix}fuselage", gtype.mjGEOM_CAPSULE, [g.fuselage_radius, 0, 0], None, "airframe", True,
              fromto=[fus_back, 0, 0, fus_front, 0, 0])
    wing_thickness = max(0.12 * g.wing_chord, 0.01)
    _add_geom(body, f"{prefix}wing", gtype.mjGEOM_BOX, [g.wing_chord / 2, g.wing_span / 2, wing_thickness / 2],
              [0.0, 0.0, 0.0], "wing", True)
    # Landing skids at the tail so that the tail-sitter can stand on its tail.
    for side, y in (("left", 1), ("right", -1)):
        _add_geom(body, f"{prefix}skid_{side}", gtype.mjGEOM_SPHERE, [max(0.02, 0.04 * half), 0, 0],
                  [fus_back, y * 0.35 * g.wing_span, 0], "airframe", True)
    if visual:
        if g.tail_span > 0:
            _add_geom(body, f"{prefix}stabiliser", gtype.mjGEOM_BOX, [g.tail_chord / 2, g.tail_span / 2, 0.006],
                      [g.tail_x, 0, 0], "tail", False)
            _add_geom(body, f"{prefix}fin", gtype.mjGEOM_BOX, [g.tail_chord / 2, 0.006, g.tail_span / 4],
                      [g.tail_x, 0, g.tail_span / 4], "tail", False)
        # Propeller disc in the body y-z plane at the nose (cylinder axis along body x).
        _add_geom(body, f"{prefix}propeller", gtype.mjGEOM_CYLINDER, [g.propeller_radius, 0.006, 0],
                  [g.nose_x + 0.02, 0, 0], "propeller", False, euler=[0, math.pi / 2, 0])
    attach_aerodynamics(spec, body, airframe, userdata=userdata)


def build_spec(airframe: Airframe, physics_dt: float, integrator: str = "RK4") -> mujoco.MjSpec:
    """MjSpec of the world with ``airframe``, integrated with ``integrator`` at ``physics_dt`` [s]."""
    spec = _world(physics_dt, integrator, airframe.gravity)
    body = spec.body("aircraft")
    _dress(spec, body, airframe, userdata=0, visual=True)
    g = airframe.geometry
    spec.site("propeller").pos = [g.nose_x, 0, 0]
    # Scale the chase camera to the aircraft.
    scale = max(g.wing_span, g.fuselage_length)
    spec.camera("chase").pos = [0, -6.0 * scale, 0.7 * scale]
    spec.camera("side").pos = [0, -3.0 * scale, 0]
    return spec


def build_fleet_spec(airframes: Sequence[Airframe], physics_dt: float, integrator: str = "RK4") -> mujoco.MjSpec:
    """MjSpec of a world with one aircraft body per airframe, ``aircraft_0`` … ``aircraft_{N-1}``.

    Each body has the template aircraft's three joints (named ``x_k``, ``z_k``, ``pitch_k``), its
    airframe's mass and inertia, the collision geometry of the single-aircraft model (no visual
    geometry, sites or cameras: a fleet is for stepping, not for rendering) and its own plugin
    instance reading ``userdata[2k]``, ``userdata[2k + 1]``. Aircraft do not collide with each
    other (their geoms have conaffinity 0); each meets only the ground. All airframes must share
    the gravity.
    """
    airframes = tuple(airframes)
    if not airframes:
        raise ValueError("a fleet needs at least one airframe")
    if len({a.gravity for a in airframes}) != 1:
        raise ValueError(f"all airframes of a fleet must share the gravity, got {sorted({a.gravity for a in airframes})}")
    spec = _world(physics_dt, integrator, airframes[0].gravity)
    prototype = spec.body("aircraft")
    joints = [(j.name, j.type, list(j.axis)) for j in prototype.joints]
    spec.delete(prototype)
    spec.nuserdata = 2 * len(airframes)
    # side by side along y, the axis the planar dynamics never use: the collision broadphase then
    # never pairs two aircraft (all overlapping at one spot, they made it quadratic in N)
    spacing = 2.0 * max(max(a.geometry.wing_span, a.geometry.fuselage_length) for a in airframes)
    for k, airframe in enumerate(airframes):
        body = spec.worldbody.add_body(name=f"aircraft_{k}", pos=[0.0, k * spacing, 0.0])
        for name, jtype, axis in joints:
            body.add_joint(name=f"{name}_{k}", type=jtype, axis=axis)
        _dress(spec, body, airframe, userdata=2 * k, visual=False)
    return spec


def build_model(airframe: Airframe, physics_dt: float, integrator: str = "RK4") -> mujoco.MjModel:
    """Compiled MjModel for ``airframe`` (see :func:`build_spec`)."""
    return build_spec(airframe, physics_dt, integrator).compile()


def build_fleet_model(airframes: Sequence[Airframe], physics_dt: float, integrator: str = "RK4") -> mujoco.MjModel:
    """Compiled MjModel of a fleet (see :func:`build_fleet_spec`)."""
    return build_fleet_spec(airframes, physics_dt, integrator).compile()
