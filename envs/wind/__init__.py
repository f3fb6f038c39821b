"""Wind models: constant wind, one-cosine gust, Dryden turbulence, their sums, and the wind of N aircraft.

Frame: the project's world frame (:mod:`tailsitter.envs.frames`), x forward (horizontal), z up;
velocities [m/s]. :func:`make_wind` builds a model from a spec; :mod:`.models` holds the
interface and how the compiled step sees a model (:class:`PluginWind`); :mod:`.dryden` the
MIL-F-8785C turbulence; :mod:`.batch` the wind of the vector env's aircraft.
"""

from tailsitter.envs.wind.dryden import (
    FT,
    KNOT,
    LOW_ALTITUDE_W20,
    DrydenParameters,
    DrydenTurbulence,
    dryden_vertical_discretisation,
    mil_f_8785c_low_altitude,
)
from tailsitter.envs.wind.models import ConstantWind, OneCosineGust, PluginWind, SumWind, WindModel
from tailsitter.envs.wind.specs import CASAU_GUST_START, PRESETS, make_wind

__all__ = [
    "CASAU_GUST_START",
    "FT",
    "KNOT",
    "LOW_ALTITUDE_W20",
    "PRESETS",
    "ConstantWind",
    "DrydenParameters",
    "DrydenTurbulence",
    "OneCosineGust",
    "PluginWind",
    "SumWind",
    "WindModel",
    "dryden_vertical_discretisation",
    "make_wind",
    "mil_f_8785c_low_altitude",
]
