"""Wind from a spec: ``make_wind(None | preset name | dict | model)``, and the named presets."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from tailsitter.envs.wind.dryden import LOW_ALTITUDE_W20, DrydenTurbulence
from tailsitter.envs.wind.models import ConstantWind, OneCosineGust, SumWind, WindModel

CASAU_GUST_START = 3.0
"""Start [s] of the ``"casau_gust"`` preset. Casau et al. only say the gust hits "during the
transition"; the Casau controller (``controllers/casau.py``) starts its transition after 2 s of
settled hover, and with the paper's reference (Fig. 7: Φ_u = 1 s⁻¹, Φ_θ = 0.7 s⁻¹) the aircraft is
mid-way through the pitch-down 1 s later, when this gust (1 s long, peak at 3.5 s) is applied.
This is our choice, not the paper's."""



# --- Specs ---------------------------------------------------------------------------------------


def _casau_gust() -> WindModel:
    # Casau et al., run 2: 10 m/s one-cosine gust along the NED −z axis, 1 s long (NOTES.md reads the
    # paper's "1 m" as 1 s). NED −z is up: world (x, z) = (x_ned, −z_ned) (frames.world_to_casau), so
    # the NED vector (0, −1) is the world vector (0, +1).
    return OneCosineGust(amplitude=10.0, direction=(0.0, 1.0), start=CASAU_GUST_START, duration=1.0)


PRESETS: dict[str, Any] = {"calm": ConstantWind, "casau_gust": _casau_gust}
"""Named wind models accepted by :func:`make_wind`."""

_DRYDEN_EXPLICIT = ("sigma_u", "sigma_w", "length_u", "length_w", "airspeed", "dt")
_DRYDEN_LOW_ALTITUDE = ("altitude", "w20", "airspeed", "dt")

MAX_SUM_DEPTH = 32
"""The deepest nesting of ``sum`` specs :func:`make_wind` builds (a sum of sums is a sum: nesting
deeper than this is refused with a ``ValueError``, checked without recursion, before anything is
built, rather than exhausting Python's recursion limit)."""

_SPEC_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    # type: (required keys, optional keys)
    "constant": ((), ("vx", "vz")),
    "gust": (("amplitude", "direction", "start", "duration"), ()),
    "dryden": ((), _DRYDEN_EXPLICIT + ("altitude", "w20")),
    "sum": (("components",), ()),
}


def make_wind(spec: Any = None, *, dt: float | None = None) -> WindModel:
    """Build a wind model from a spec.

    Accepted specs:

    - ``None`` or ``"calm"``: ``ConstantWind()``; a :class:`WindModel`: itself.
    - ``"casau_gust"``: Casau et al. run 2, ``OneCosineGust(10.0, (0, 1), CASAU_GUST_START, 1.0)``
      (10 m/s upwards in the world frame, 1 s long).
    - dicts, SI units:
      ``{"type": "constant", "vx": .., "vz": ..}``;
      ``{"type": "gust", "amplitude": .., "direction": angle or (dx, dz), "start": .., "duration": ..}``;
      ``{"type": "dryden", "sigma_u": .., "sigma_w": .., "length_u": .., "length_w": .., "airspeed": .., "dt": ..}``
      or the MIL-F-8785C low-altitude form ``{"type": "dryden", "altitude": .., "w20": .. or "light" |
      "moderate" | "severe", "airspeed": .., "dt": ..}``;
      ``{"type": "sum", "components": [spec, ...]}``.

    Args:
        spec: the spec.
        dt: default Dryden step [s] (the physics step) for dryden dicts that do not give ``dt``.

    Raises:
        ValueError: unknown name, type or key, or a missing or invalid value; the message lists
            what is accepted; ``sum`` specs nested more than :data:`MAX_SUM_DEPTH` deep.
    """
    _check_sum_depth(spec)
    return _make_wind(spec, dt)


def _check_sum_depth(spec: Any) -> None:
    """``ValueError`` if ``sum`` specs nest deeper than :data:`MAX_SUM_DEPTH` (an explicit stack, no recursion)."""
    stack = [(spec, 0)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, Mapping) and node.get("type") == "sum":
            if depth >= MAX_SUM_DEPTH:
                raise ValueError(f"wind spec: 'sum' specs nested more than {MAX_SUM_DEPTH} deep in 'components'; "
                                 "a sum of sums is one sum: list the components in one 'sum'")
            components = node.get("components")
            if isinstance(components, Sequence) and not isinstance(components, str):
                stack.extend((c, depth + 1) for c in components)


def _make_wind(spec: Any, dt: float | None) -> WindModel:
    if spec is None:
        return ConstantWind()
    if isinstance(spec, WindModel):
        return spec
    if isinstance(spec, str):
        if spec not in PRESETS:
            raise ValueError(f"unknown wind preset {spec!r}; known presets: {sorted(PRESETS)}")
        return PRESETS[spec]()
    if not isinstance(spec, Mapping):
        raise ValueError(
            f"wind spec must be None, a WindModel, a preset name {sorted(PRESETS)} or a dict with a 'type' in "
            f"{sorted(_SPEC_KEYS)}, got {spec!r}"
        )
    spec = dict(spec)
    kind = spec.pop("type", None)
    if kind not in _SPEC_KEYS:
        raise ValueError(f"wind spec dict needs 'type' in {sorted(_SPEC_KEYS)}, got {kind!r}")
    required, optional = _SPEC_KEYS[kind]
    unknown = sorted(set(spec) - set(required) - set(optional))
    if unknown:
        raise ValueError(f"unknown keys {unknown} for wind type {kind!r}; accepted: {list(required + optional)}")
    missing = [k for k in required if k not in spec]
    if missing:
        raise ValueError(f"wind type {kind!r} is missing keys {missing}; required: {list(required)}")
    if kind == "constant":
        return ConstantWind(**spec)
    if kind == "gust":
        return OneCosineGust(**spec)
    if kind == "sum":
        components = spec["components"]
        if isinstance(components, (str, Mapping)) or not isinstance(components, Sequence) or not components:
            raise ValueError(f"'components' of a sum wind must be a non-empty list of wind specs, got {components!r}")
        return SumWind(*(_make_wind(c, dt) for c in components))
    # dryden
    if "dt" not in spec and dt is not None:
        spec["dt"] = dt
    keys = set(spec)
    if keys == set(_DRYDEN_EXPLICIT):
        return DrydenTurbulence(**spec)
    if keys == set(_DRYDEN_LOW_ALTITUDE):
        w20 = spec["w20"]
        if isinstance(w20, str):
            if w20 not in LOW_ALTITUDE_W20:
                raise ValueError(f"unknown turbulence level w20={w20!r}; known: {sorted(LOW_ALTITUDE_W20)} or a speed in m/s")
            spec["w20"] = LOW_ALTITUDE_W20[w20]
        return DrydenTurbulence.low_altitude(**spec)
    raise ValueError(
        f"a dryden wind spec needs exactly the keys {list(_DRYDEN_EXPLICIT)} or {list(_DRYDEN_LOW_ALTITUDE)} "
        f"(dt may come from make_wind(..., dt=)), got {sorted(keys)}"
    )
