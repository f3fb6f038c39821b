"""The compiled aerodynamics (``envs/native/``): loading, the parameter array, array calls.

One C implementation of the aerodynamic wrench serves the MuJoCo engine plugin
``tailsitter.aero`` (inside every integrator stage of ``mj_step``) and the Python functions of
:mod:`tailsitter.envs.physics.aero` and :mod:`tailsitter.envs.physics.wrench` (through the array functions
here). Loading this module registers the plugin with MuJoCo, so a model that uses it compiles.

The library is built at install time (``setup.py``) against the headers and ``libmujoco`` of
the pinned ``mujoco`` wheel; loading it with another MuJoCo raises ``ImportError``.

Units SI, frames of :mod:`tailsitter.envs.frames`.
"""

from __future__ import annotations

import ctypes
import importlib.util
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from tailsitter.envs.physics.airframes import Airframe

PLUGIN_NAME = "tailsitter.aero"
"""Name of the MuJoCo engine plugin (a passive-force plugin attached to the aircraft body)."""


def _load() -> ctypes.CDLL:
    spec = importlib.util.find_spec("tailsitter.envs.physics._aero")
    if spec is None or not spec.origin:
        raise ImportError(
            "tailsitter's compiled aerodynamics (tailsitter/envs/physics/_aero*.so) are not built; "
            "install the package with `pip install -e .` (or `make install`), which compiles them with gcc"
        )
    library = ctypes.CDLL(spec.origin)  # its constructor registers the plugin with MuJoCo
    built, running = library.ts_mujoco_header_version(), mujoco.mj_version()
    if built != running:
        raise ImportError(
            f"tailsitter's MuJoCo plugin ({spec.origin}) was compiled against MuJoCo {built} but MuJoCo "
            f"{running} is installed; reinstall tailsitter (pip install --force-reinstall --no-deps .)"
        )
    return library


LIBRARY = _load()
LIBRARY_PATH: str = LIBRARY._name

_double_p = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_err_t = ctypes.c_char_p
LIBRARY.ts_state_slot.argtypes = [ctypes.c_char_p]
LIBRARY.ts_check_params.argtypes = [_double_p, ctypes.c_int, _err_t, ctypes.c_int]
LIBRARY.ts_coefficients_array.argtypes = [
    ctypes.c_int, _double_p, ctypes.c_long, _double_p, _double_p, _double_p, _err_t, ctypes.c_int,
]
LIBRARY.ts_wrench_array.argtypes = [
    _double_p, ctypes.c_int, ctypes.c_long, _double_p, _double_p, _double_p, _double_p, _double_p,
    ctypes.c_void_p, _err_t, ctypes.c_int,
]
LIBRARY.ts_wind_array.argtypes = [_double_p, ctypes.c_long, _double_p, _double_p]
LIBRARY.ts_wind_array.restype = None
LIBRARY.ts_refresh_outputs.argtypes = [ctypes.c_long, _double_p, _double_p, _double_p, _double_p]
LIBRARY.ts_refresh_outputs.restype = None
LIBRARY.ts_coefficients_one.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p]
LIBRARY.ts_coefficients_one.restype = None

PARAMS_VERSION: int = LIBRARY.ts_params_version()
MAX_SURFACES: int = LIBRARY.ts_max_surfaces()
MAX_GUSTS: int = LIBRARY.ts_max_gusts()
STATE_SIZE: int = LIBRARY.ts_plugin_nstate()
"""Number of plugin_state slots per aircraft."""
SURFACE_OUT_FIELDS = ("alpha", "airspeed", "lift_x", "lift_z", "drag_x", "drag_z")
"""Per-surface outputs [rad, m/s, N, N, N, N], in this order."""


def state_slot(name: str) -> int:
    """Index of a named slot of the plugin state (see ``envs/native/plugin_state.h``)."""
    slot = LIBRARY.ts_state_slot(name.encode())
    if slot < 0:
        raise ValueError(f"unknown plugin state slot {name!r}")
    return slot


def _slots(name: str, count: int) -> slice:
    """The ``count`` consecutive slots from ``name`` on."""
    start = state_slot(name)
    return slice(start, start + count)


class Slots:
    """Indices of the plugin_state slots by name (inputs, then outputs)."""

    AERO_SCALE = state_slot("aero_scale")
    LOCAL_TIME = state_slot("local_time")
    STEP_START = state_slot("step_start")
    OUTPUTS_AT = state_slot("outputs_at")
    WIND = _slots("wind_x", 2)
    TURBULENCE_T = _slots("turbulence_t0", 2)
    TURBULENCE_0 = _slots("turbulence_x0", 2)
    TURBULENCE_1 = _slots("turbulence_x1", 2)
    NGUST = state_slot("ngust")
    GUST = state_slot("gust")
    CONTACT_SPEED = state_slot("contact_speed")
    OUT_TIME = state_slot("out_time")
    OUT_WIND = _slots("out_wind_x", 2)
    OUT_WRENCH = _slots("out_force_x", 3)
    OUT_SURFACE = state_slot("out_surface")
    BINDING_START = state_slot("binding")  # from here on: the model's configuration, parsed at reset


def _error_buffer() -> ctypes.Array:
    return ctypes.create_string_buffer(300)


def _raise(err: ctypes.Array, what: str) -> None:
    raise ValueError(f"{what}: {err.value.decode()}")


def pack_params(airframe: Airframe) -> np.ndarray:
    """The flat parameter array of ``airframe`` (layout in ``envs/native/aero_model.h``)."""
    if len(airframe.surfaces) > MAX_SURFACES:
        raise ValueError(f"airframe {airframe.name!r} has {len(airframe.surfaces)} surfaces; at most {MAX_SURFACES}")
    values = [
        float(PARAMS_VERSION),
        airframe.air_density,
        airframe.propeller_disk_area or 0.0,
        airframe.torque_force_coupling,
        float(len(airframe.surfaces)),
    ]
    for surface in airframe.surfaces:
        kind, model_params = native_model(surface.coefficients)
        values += [surface.area, surface.x_ac, surface.slipstream_area, float(kind)]
        values += list(model_params) + [0.0] * (8 - len(model_params))
    params = np.array(values, dtype=np.float64)
    err = _error_buffer()
    if LIBRARY.ts_check_params(params, params.size, err, len(err)) != 0:
        _raise(err, f"airframe {airframe.name!r}")
    return params


def params_text(params: np.ndarray) -> str:
    """The parameter array as the plugin's ``params`` attribute (exact round-trip: repr)."""
    return " ".join(repr(float(v)) for v in params)


def native_model(model) -> tuple[int, tuple[float, ...]]:
    """``(kind, parameters)`` of a coefficient model; ``ValueError`` for a model with no compiled form."""
    try:
        return model.native
    except AttributeError:
        raise ValueError(
            f"coefficient model {model!r} has no compiled form; the simulator runs the models of "
            "tailsitter.envs.physics.aero (BlendedNacaModel, BeardMcLainModel, FlatPlateModel, SmallAngleModel)"
        ) from None


def coefficients(kind: int, model_params, alpha) -> tuple[np.ndarray, np.ndarray]:
    """(c_L, c_D) of a compiled model at angles of attack ``alpha`` [rad] (any shape)."""
    a = np.asarray(alpha, dtype=np.float64)  # (ascontiguousarray would make a 0-d array 1-d)
    flat = np.ascontiguousarray(a.reshape(-1))
    cl = np.empty_like(flat)
    cd = np.empty_like(flat)
    p = np.zeros(8)
    p[: len(model_params)] = model_params
    err = _error_buffer()
    if LIBRARY.ts_coefficients_array(kind, p, flat.size, flat, cl, cd, err, len(err)) != 0:
        _raise(err, "coefficient model")
    return cl.reshape(a.shape), cd.reshape(a.shape)


def wrench(params: np.ndarray, states, wind=(0.0, 0.0), thrust=0.0, scale=1.0, surfaces: bool = False):
    """Aerodynamic wrench ``(..., 3)`` = (F_x, F_z, M) [N, N, N·m] for states ``(..., 6)``.

    ``wind`` ``(..., 2)`` [m/s], ``thrust`` [N] and ``scale`` [-] broadcast against the states'
    leading shape. With ``surfaces=True`` also returns ``(..., S, 6)`` per-surface outputs
    (:data:`SURFACE_OUT_FIELDS`).
    """
    s = np.asarray(states, dtype=np.float64)
    if s.ndim == 0 or s.shape[-1] != 6:
        raise ValueError(f"states must have shape (..., 6) = (x, z, theta, vx, vz, q), got {s.shape}")
    w = np.asarray(wind, dtype=np.float64)
    if w.ndim == 0 or w.shape[-1] != 2:
        raise ValueError(f"wind must have shape (..., 2) = (wx, wz), got {w.shape}")
    shape = np.broadcast_shapes(s.shape[:-1], w.shape[:-1], np.shape(thrust), np.shape(scale))
    s = np.ascontiguousarray(np.broadcast_to(s, shape + (6,))).reshape(-1, 6)
    w = np.ascontiguousarray(np.broadcast_to(w, shape + (2,))).reshape(-1, 2)
    t = np.ascontiguousarray(np.broadcast_to(np.asarray(thrust, dtype=np.float64), shape)).reshape(-1)
    k = np.ascontiguousarray(np.broadcast_to(np.asarray(scale, dtype=np.float64), shape)).reshape(-1)
    n = s.shape[0]
    out = np.empty((n, 3))
    nsurface = int(params[4])
    per_surface = np.empty((n, nsurface, 6)) if surfaces else None
    err = _error_buffer()
    address = per_surface.ctypes.data if per_surface is not None and per_surface.size else None
    if LIBRARY.ts_wrench_array(params, params.size, n, s, w, t, k, out, address, err, len(err)) != 0:
        _raise(err, "aerodynamic wrench")
    if surfaces:
        return out.reshape(shape + (3,)), per_surface.reshape(shape + (nsurface, 6))
    return out.reshape(shape + (3,))


def refresh_outputs(plugin_state: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, thrust: np.ndarray) -> None:
    """Recompute, in place, the outputs of n aircraft (plugin_state ``(n, STATE_SIZE)``, C-contiguous)
    at their state (``qpos``, ``qvel`` ``(n, 3)``) and ``thrust`` ``(n,)`` [N], at their own clocks;
    the same compiled code as the plugin's, for aircraft reset outside ``mj_resetData``."""
    if plugin_state.ndim != 2 or plugin_state.shape[1] != STATE_SIZE or not plugin_state.flags.c_contiguous:
        raise ValueError(f"plugin_state must be a C-contiguous (n, {STATE_SIZE}) array, got {plugin_state.shape}")
    n = plugin_state.shape[0]
    q = np.ascontiguousarray(qpos, dtype=np.float64).reshape(n, 3)
    v = np.ascontiguousarray(qvel, dtype=np.float64).reshape(n, 3)
    t = np.ascontiguousarray(thrust, dtype=np.float64).reshape(n)
    LIBRARY.ts_refresh_outputs(n, plugin_state, q, v, t)


def wind_at(plugin_state: np.ndarray, times) -> np.ndarray:
    """Wind ``(..., 2)`` [m/s] that the plugin sees at ``times`` [s], from one aircraft's plugin state."""
    st = np.ascontiguousarray(plugin_state, dtype=np.float64)
    if st.shape != (STATE_SIZE,):
        raise ValueError(f"plugin_state must have shape ({STATE_SIZE},), got {st.shape}")
    t = np.asarray(times, dtype=np.float64)
    out = np.empty(t.shape + (2,))
    LIBRARY.ts_wind_array(st, t.size, np.ascontiguousarray(t.reshape(-1)), out.reshape(-1, 2))
    return out
