"""The compiled aerodynamics (``envs/physics/native/``): loading, the layout, the parameter array, array calls.

One C implementation of the aerodynamic wrench serves the MuJoCo engine plugin
``tailsitter.aero`` (inside every integrator stage of ``mj_step``) and the Python functions of
:mod:`tailsitter.envs.physics.aero` and :mod:`tailsitter.envs.physics.wrench` (through the array functions
here). Loading this module registers the plugin with MuJoCo, so a model that uses it compiles.

The library is built at install time (``setup.py``) against the headers and ``libmujoco`` of
the pinned ``mujoco`` wheel; loading it with another MuJoCo raises ``ImportError``. The layout of the
parameter array and of the plugin state (sizes, strides, slot offsets, field names) is read from the
library, not written again here. Every array call checks its arguments (shape, dtype, contiguity
here; counts, parameters and plugin-state blocks in C) and raises ``ValueError`` with a message.

Units SI, frames of :mod:`tailsitter.envs.frames`.
"""

from __future__ import annotations

import ctypes
import importlib.util

import mujoco
import numpy as np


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
_c_int, _c_long, _c_double = ctypes.c_int, ctypes.c_long, ctypes.c_double


def _declare(name: str, argtypes: list, restype=ctypes.c_int) -> None:
    function = getattr(LIBRARY, name)
    function.argtypes = argtypes
    function.restype = restype


_declare("ts_state_slot", [ctypes.c_char_p])
_declare("ts_layout", [ctypes.c_char_p])
_declare("ts_state_tag", [], _c_double)
_declare("ts_surface_out_field", [_c_int], ctypes.c_char_p)
_declare("ts_check_params", [_double_p, _c_int, _err_t, _c_int])
_declare("ts_check_model", [_c_int, _double_p, _err_t, _c_int])
_declare("ts_coefficients_array", [_c_int, _double_p, _c_long, _double_p, _double_p, _double_p, _err_t, _c_int])
_declare("ts_wrench_array", [_double_p, _c_int, _c_long, _double_p, _double_p, _double_p, _double_p, _double_p,
                             _double_p, ctypes.c_void_p, _c_int, ctypes.c_void_p, _err_t, _c_int])
_declare("ts_derivative_array", [_double_p, _c_int, _c_double, _c_double, _c_double, _c_long, _double_p, _double_p,
                                 _double_p, _double_p, _double_p, _double_p, _err_t, _c_int])
_declare("ts_reset_states", [_c_long, _double_p, ctypes.c_void_p, _err_t, _c_int])
_declare("ts_refresh_outputs", [_double_p, _c_int, _c_long, _double_p, _double_p, _double_p, _double_p, _err_t,
                                _c_int])
_declare("ts_wind_array", [_double_p, _c_long, _double_p, _double_p, _err_t, _c_int])
_declare("ts_gust_row", [_c_double, _c_double, _c_double, _c_double, _c_double, _double_p, _err_t, _c_int])
_declare("ts_gust_at", [ctypes.c_void_p, _c_double, ctypes.c_void_p], None)
_declare("ts_coefficients_one", [_c_int, ctypes.c_void_p, _c_double, ctypes.c_void_p], None)
_declare("ts_plugin_live_configs", [], _c_long)
_declare("ts_quiet_begin", [])
_declare("ts_quiet_end", [_err_t, _c_int])


def _layout(name: str) -> int:
    value = LIBRARY.ts_layout(name.encode())
    if value < 0:  # pragma: no cover - a mismatch between this file and the library
        raise ImportError(f"tailsitter's compiled aerodynamics do not export the layout value {name!r}")
    return value


PARAMS_VERSION: int = _layout("params_version")
MAX_SURFACES: int = _layout("max_surfaces")
MAX_GUSTS: int = _layout("max_gusts")
MAX_DELAY: int = _layout("max_delay")
"""Longest pure delay of the actuators' commands [physics steps]."""
STATE_SIZE: int = _layout("state_size")
"""Number of plugin_state slots per aircraft."""
GUST_STRIDE: int = _layout("gust_stride")
"""Slots per gust row: amplitude_x, amplitude_z [m/s], start [s], duration [s] (:func:`gust_row`)."""
SURFACE_OUT_STRIDE: int = _layout("surface_out_stride")
PARAMS_HEADER: int = _layout("params_header")
PARAMS_SURFACE_STRIDE: int = _layout("params_surface_stride")
MODEL_NPARAM: int = _layout("model_nparam")
"""Parameters per coefficient model in the parameter array (a model's own, then zeros)."""
STATE_TAG: float = LIBRARY.ts_state_tag()
"""The value of slot ``tag`` in a block the plugin reset (``mj_resetData``, :func:`reset_states`)."""
SURFACE_OUT_FIELDS: tuple[str, ...] = tuple(
    LIBRARY.ts_surface_out_field(i).decode() for i in range(SURFACE_OUT_STRIDE)
)
"""Per-surface outputs [rad, m/s, N, N, N, N], in this order."""


def state_slot(name: str) -> int:
    """Index of a named slot of the plugin state (see ``envs/physics/native/plugin_state.h``)."""
    slot = LIBRARY.ts_state_slot(name.encode())
    if slot < 0:
        raise ValueError(f"unknown plugin state slot {name!r}")
    return slot


def _slots(name: str, count: int) -> slice:
    """The ``count`` consecutive slots from ``name`` on."""
    start = state_slot(name)
    return slice(start, start + count)


class Slots:
    """Indices of the plugin_state slots by name (the tag, inputs, then outputs)."""

    TAG = state_slot("tag")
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
    ACT_DELAY = state_slot("actuator_delay")
    ACT_LAG = _slots("thrust_lag", 2)
    """Time constants [s] of (thrust, pitch input)."""
    ACT_RATE = _slots("thrust_rate", 2)
    """Rate limits of (thrust [N/s], pitch input [N·m/s or rad/s])."""
    ACT_PRIMED = state_slot("actuator_primed")
    ACT_VALUE = _slots("actuator_value", 2)
    ACT_HEAD = state_slot("actuator_head")
    ACT_QUEUE = state_slot("actuator_queue")
    CONTACT_SPEED = state_slot("contact_speed")
    OUT_TIME = state_slot("out_time")
    OUT_ACTUATORS = _slots("out_thrust", 2)
    """What the actuators apply now: thrust [N], pitch input (torque [N·m] or deflection [rad])."""
    OUT_ELEVATOR_MOMENT = state_slot("out_elevator_moment")
    OUT_WIND = _slots("out_wind_x", 2)
    OUT_WRENCH = _slots("out_force_x", 3)
    OUT_SURFACE = state_slot("out_surface")
    OUT_MAIN_SURFACE = _slots("out_surface", SURFACE_OUT_STRIDE)
    """The first (main) surface's output row."""
    BINDING_START = STATE_SIZE
    """The end of the block. (The model's configuration is no longer kept in plugin_state: a whole
    block, ``[:BINDING_START]``, is inputs and outputs; kept for code that copies that range.)"""


def gust_slots(g: int) -> slice:
    """The slots of gust row ``g`` (0 .. :data:`MAX_GUSTS` - 1)."""
    if not 0 <= g < MAX_GUSTS:
        raise ValueError(f"gust row must be in [0, {MAX_GUSTS}), got {g}")
    start = Slots.GUST + g * GUST_STRIDE
    return slice(start, start + GUST_STRIDE)


def _error_buffer() -> ctypes.Array:
    return ctypes.create_string_buffer(300)


def _raise(err: ctypes.Array, what: str) -> None:
    raise ValueError(f"{what}: {err.value.decode()}")


def _call(function, *args, what: str) -> None:
    """Call a compiled function that returns 0 or -1 with a message; ``ValueError`` on -1."""
    err = _error_buffer()
    if function(*args, err, len(err)) != 0:
        _raise(err, what)


def _blocks(plugin_state: np.ndarray, what: str = "plugin_state") -> int:
    """The number of blocks of a C-contiguous float64 ``(n, STATE_SIZE)`` array; ``ValueError`` otherwise."""
    if (not isinstance(plugin_state, np.ndarray) or plugin_state.dtype != np.float64 or plugin_state.ndim != 2
            or plugin_state.shape[1] != STATE_SIZE or not plugin_state.flags.c_contiguous
            or not plugin_state.flags.writeable):
        shape = getattr(plugin_state, "shape", None)
        dtype = getattr(plugin_state, "dtype", type(plugin_state).__name__)
        raise ValueError(f"{what} must be a writeable C-contiguous float64 (n, {STATE_SIZE}) array, got {shape} "
                         f"{dtype}")
    return plugin_state.shape[0]


def _rows(values, n: int, width: int | None, what: str) -> np.ndarray:
    """``values`` as a C-contiguous float64 array of shape ``(n, width)`` (or ``(n,)``), exactly."""
    a = np.ascontiguousarray(values, dtype=np.float64)
    shape = (n,) if width is None else (n, width)
    if a.shape != shape:
        raise ValueError(f"{what} must have shape {shape}, got {a.shape}")
    return a


def _params(params) -> np.ndarray:
    p = np.ascontiguousarray(params, dtype=np.float64)
    if p.ndim != 1:
        raise ValueError(f"the parameter array must be 1-d, got shape {p.shape}")
    return p


_NSURFACE = 4
"""Index of the surface count in the parameter array (aero_model.h)."""


def pack_params(air_density: float, propeller_disk_area: float, torque_force_coupling: float, surfaces,
                what: str = "airframe", elevator: int = -1, elevator_effectiveness: float = 0.0) -> np.ndarray:
    """The flat parameter array of an airframe (layout in ``envs/physics/native/aero_model.h``),
    checked by the compiled code (``ValueError`` naming ``what``): air density [kg/m³], propeller
    disk area [m²], Hauser's torque-force coupling [1/m], and ``surfaces`` as ``(area [m²], x_ac
    [m], slipstream area [m²], (kind, model parameters))`` (:func:`native_model`). An
    :class:`~tailsitter.envs.physics.airframes.Airframe`'s is its ``native_params()``. ``elevator``:
    -1 (the pitch input is a torque [N·m]) or the index of the surface whose elevator the pitch
    input deflects [rad], with effectiveness τ_e = dα/dδ_e [-] (Casau (4))."""
    surfaces = list(surfaces)
    if len(surfaces) > MAX_SURFACES:
        raise ValueError(f"{what} has {len(surfaces)} surfaces; at most {MAX_SURFACES}")
    values = [float(PARAMS_VERSION), air_density, propeller_disk_area, torque_force_coupling, float(len(surfaces)),
              float(elevator), float(elevator_effectiveness)]
    for area, x_ac, slipstream_area, (kind, model_params) in surfaces:
        values += [area, x_ac, slipstream_area, float(kind)]
        values += list(model_params) + [0.0] * (MODEL_NPARAM - len(model_params))
    params = np.array(values, dtype=np.float64)
    _call(LIBRARY.ts_check_params, params, params.size, what=what)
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


def _model_params(model_params) -> np.ndarray:
    if len(model_params) > MODEL_NPARAM:
        raise ValueError(f"a coefficient model has at most {MODEL_NPARAM} parameters, got {len(model_params)}")
    p = np.zeros(MODEL_NPARAM)
    p[: len(model_params)] = model_params
    return p


def check_model(kind: int, model_params) -> None:
    """``ValueError`` unless ``(kind, model_params)`` is a compiled coefficient model whose
    coefficients are finite for every angle of attack."""
    _call(LIBRARY.ts_check_model, int(kind), _model_params(model_params), what="coefficient model")


def coefficients(kind: int, model_params, alpha) -> tuple[np.ndarray, np.ndarray]:
    """(c_L, c_D) of a compiled model at angles of attack ``alpha`` [rad] (any shape)."""
    a = np.asarray(alpha, dtype=np.float64)  # (ascontiguousarray would make a 0-d array 1-d)
    flat = np.ascontiguousarray(a.reshape(-1))
    cl = np.empty_like(flat)
    cd = np.empty_like(flat)
    _call(LIBRARY.ts_coefficients_array, int(kind), _model_params(model_params), flat.size, flat, cl, cd,
          what="coefficient model")
    return cl.reshape(a.shape), cd.reshape(a.shape)


def _broadcast(states, wind, *per_state) -> tuple[tuple[int, ...], np.ndarray, np.ndarray, list[np.ndarray]]:
    """States ``(..., 6)``, wind ``(..., 2)`` and per-state scalars broadcast to one leading shape,
    flattened and C-contiguous."""
    s = np.asarray(states, dtype=np.float64)
    if s.ndim == 0 or s.shape[-1] != 6:
        raise ValueError(f"states must have shape (..., 6) = (x, z, theta, vx, vz, q), got {s.shape}")
    w = np.asarray(wind, dtype=np.float64)
    if w.ndim == 0 or w.shape[-1] != 2:
        raise ValueError(f"wind must have shape (..., 2) = (wx, wz), got {w.shape}")
    scalars = [np.asarray(v, dtype=np.float64) for v in per_state]
    shape = np.broadcast_shapes(s.shape[:-1], w.shape[:-1], *(v.shape for v in scalars))
    s = np.ascontiguousarray(np.broadcast_to(s, shape + (6,))).reshape(-1, 6)
    w = np.ascontiguousarray(np.broadcast_to(w, shape + (2,))).reshape(-1, 2)
    flat = [np.ascontiguousarray(np.broadcast_to(v, shape)).reshape(-1) for v in scalars]
    return shape, s, w, flat


def wrench(params: np.ndarray, states, wind=(0.0, 0.0), thrust=0.0, scale=1.0, surfaces: bool = False,
           deflection=0.0, elevator_moment: bool = False):
    """Aerodynamic wrench ``(..., 3)`` = (F_x, F_z, M) [N, N, N·m] for states ``(..., 6)``.

    ``wind`` ``(..., 2)`` [m/s], ``thrust`` [N], ``scale`` [-] and ``deflection`` (of a surface
    elevator [rad]; unused without one) broadcast against the states' leading shape. With
    ``surfaces=True`` also returns ``(..., S, 6)`` per-surface outputs (:data:`SURFACE_OUT_FIELDS`);
    with ``elevator_moment=True`` also the elevator's moment ``(...)`` [N·m] (its surface's moment
    at this deflection minus at none; 0 without a surface elevator).
    """
    params = _params(params)
    shape, s, w, (t, k, e) = _broadcast(states, wind, thrust, scale, deflection)
    n = s.shape[0]
    out = np.empty((n, 3))
    # room for the surfaces the array says it has; the compiled code checks the array first
    count = float(params[_NSURFACE]) if params.size >= PARAMS_HEADER else -1.0
    nsurface = int(count) if 0 <= count <= MAX_SURFACES and count == int(count) else 0
    per_surface = np.empty((n, nsurface, SURFACE_OUT_STRIDE)) if surfaces else None
    address = per_surface.ctypes.data if per_surface is not None and per_surface.size else None
    moment = np.empty(n) if elevator_moment else None
    _call(LIBRARY.ts_wrench_array, params, params.size, n, s, w, t, e, k, out, address, nsurface,
          None if moment is None or not n else moment.ctypes.data, what="aerodynamic wrench")
    result = [out.reshape(shape + (3,))]
    if surfaces:
        result.append(per_surface.reshape(shape + (nsurface, SURFACE_OUT_STRIDE)))
    if elevator_moment:
        result.append(moment.reshape(shape))
    return result[0] if len(result) == 1 else tuple(result)


def state_derivative(params: np.ndarray, mass: float, inertia_yy: float, gravity: float, states, thrust, torque,
                     wind=(0.0, 0.0), deflection=0.0) -> np.ndarray:
    """d/dt ``(..., 6)`` of states ``(..., 6)`` = (x, z, theta, vx, vz, q) under ``thrust`` [N],
    ``torque`` [N·m], the ``deflection`` of a surface elevator [rad] and ``wind`` ``(..., 2)``
    [m/s] (broadcast): the plugin's generalized force (aerodynamics, thrust along the nose,
    torque, Hauser's coupling) over ``mass`` [kg] and ``inertia_yy`` [kg·m²], gravity [m/s²]
    along -z."""
    params = _params(params)
    shape, s, w, (t, q, e) = _broadcast(states, wind, thrust, torque, deflection)
    out = np.empty((s.shape[0], 6))
    _call(LIBRARY.ts_derivative_array, params, params.size, float(mass), float(inertia_yy), float(gravity),
          s.shape[0], s, w, t, q, e, out, what="state derivative")
    return out.reshape(shape + (6,))


def reset_states(plugin_state: np.ndarray, step_start=None) -> None:
    """Reset, in place, n plugin_state blocks ``(n, STATE_SIZE)`` as the plugin's own reset does
    (zeros, aero_scale 1, the tag), with ``step_start`` ``(n,)`` [s] (the ``mjData.time`` of each
    aircraft's simulation; default 0): for aircraft reset outside ``mj_resetData``."""
    n = _blocks(plugin_state)
    start = None if step_start is None else _rows(step_start, n, None, "step_start")
    _call(LIBRARY.ts_reset_states, n, plugin_state, None if start is None else start.ctypes.data,
          what="reset_states")


def refresh_outputs(params: np.ndarray, plugin_state: np.ndarray, qpos, qvel, thrust) -> None:
    """Recompute, in place, the outputs of n aircraft of the airframe ``params`` (plugin_state
    ``(n, STATE_SIZE)``, C-contiguous float64) at their state (``qpos``, ``qvel`` ``(n, 3)``) and
    ``thrust`` ``(n,)`` [N], at their own clocks; the same compiled code as the plugin's, for
    aircraft reset outside ``mj_resetData``. ``ValueError`` (nothing written) for a block that
    was not reset (:func:`reset_states`) or holds a gust count outside [0, MAX_GUSTS]."""
    params = _params(params)
    n = _blocks(plugin_state)
    q = _rows(qpos, n, 3, "qpos")
    v = _rows(qvel, n, 3, "qvel")
    t = _rows(thrust, n, None, "thrust")
    _call(LIBRARY.ts_refresh_outputs, params, params.size, n, plugin_state, q, v, t, what="refresh_outputs")


def wind_at(plugin_state: np.ndarray, times) -> np.ndarray:
    """Wind ``(..., 2)`` [m/s] that the plugin sees at ``times`` [s], from one aircraft's plugin state."""
    st = np.ascontiguousarray(plugin_state, dtype=np.float64)
    if st.shape != (STATE_SIZE,):
        raise ValueError(f"plugin_state must have shape ({STATE_SIZE},), got {st.shape}")
    t = np.asarray(times, dtype=np.float64)
    out = np.empty(t.shape + (2,))
    _call(LIBRARY.ts_wind_array, st, t.size, np.ascontiguousarray(t.reshape(-1)), out.reshape(-1, 2), what="wind_at")
    return out


def gust_row(amplitude: float, direction: tuple[float, float], start: float, duration: float) -> np.ndarray:
    """The row of :data:`GUST_STRIDE` slots the plugin reads for a one-cosine gust of peak
    ``amplitude`` [m/s] along the unit vector ``direction`` (dx, dz), from ``start`` [s] for
    ``duration`` [s] (> 0)."""
    row = np.empty(GUST_STRIDE)
    _call(LIBRARY.ts_gust_row, float(amplitude), float(direction[0]), float(direction[1]), float(start),
          float(duration), row, what="one-cosine gust")
    return row


def live_configs() -> int:
    """Per-(MjData, aircraft) configurations the plugin holds (freed with their MjData)."""
    return LIBRARY.ts_plugin_live_configs()


class QuietDivergence:
    """A context in which MuJoCo's divergence warnings (non-finite or huge qpos, qvel, qacc) are
    neither printed nor appended to ``MUJOCO_LOG.TXT`` but counted (``count``, the last one in
    ``message``), for the caller to report through Python's warnings; any other MuJoCo warning
    goes to the handler installed before (``native/quiet_warnings.c``). For a fleet's
    ``Batch.step``, whose per-thread data Python cannot prime as a single ``MjData``'s counters."""

    def __enter__(self) -> QuietDivergence:
        self.count, self.message = 0, ""
        self._active = LIBRARY.ts_quiet_begin() == 0  # nested: the outer context counts
        return self

    def __exit__(self, *exc) -> None:
        if self._active:
            buffer = _error_buffer()
            self.count = LIBRARY.ts_quiet_end(buffer, len(buffer))
            self.message = buffer.value.decode(errors="replace")
