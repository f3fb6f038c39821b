"""Two namespaces of the same functions: for floats (one aircraft) and for numpy arrays (many).

Everything that flies an aircraft — a task's observation, reward terms, success and termination,
the env's clipping, envelope and ``info`` — is written once, as a function that takes ``xp``
first and calls only ``xp.<name>`` and plain arithmetic (``+ - * / ** < <= & |``; never ``and``,
``or``, ``not`` or ``if`` on a value). The single env passes :data:`FLOATS` and Python floats
(``math`` speed: a numpy call on a float costs about a microsecond), the vector env
:data:`ARRAYS` and arrays of shape ``(N,)``, one entry per aircraft.

=====================  ================================  ================================
function               FLOATS (Python floats, bools)     ARRAYS (numpy, elementwise)
=====================  ================================  ================================
sqrt cos sin atan2     ``math``                          ``numpy``
hypot exp log floor    ``math``                          ``numpy``
abs                    ``abs``                           ``numpy.abs``
minimum maximum        the smaller, larger of two        ``numpy.minimum`` ``maximum``
clip(v, lo, hi)        ``min(max(v, lo), hi)``           ``numpy.clip``
where(c, a, b)         ``a if c else b``                 ``numpy.where``
logical_not(c)         ``not c``                         ``~c``
wrap_angle(a)          into [-π, π)                      into [-π, π)
isfinite(v) isnan(v)   ``math``                          ``numpy``
all(c) any(c)          ``bool(c)``                       ``bool(c.all())`` ``bool(c.any())``
mod(a, b)              ``a % b``                         ``numpy.mod``
index(x, n)            ``min(int(x), n - 1)``            the same, elementwise (an index array)
take(table, k)         ``table[k]`` (a list)             ``table[k]`` (an array, k an index array)
pair(a, b)             ``(a, b)``                        ``(N, 2)`` columns
where_pair(c, v, p)    ``(v, v) if c else p``            rows of ``p`` where ``c`` set to ``v``
=====================  ================================  ================================

``&`` and ``|`` work on Python bools and numpy bool arrays alike; ``~`` does not (``~True`` is
-2), hence ``logical_not``. Constants broadcast: a reward term may be the float ``w.alive`` in
both namespaces (the vector env broadcasts it to ``(N,)``).
"""

from __future__ import annotations

import math
import operator
from types import SimpleNamespace

import numpy as np

from tailsitter.envs.frames import wrap_angle, wrap_angle_array


def _where(condition, a, b):
    return a if condition else b


def _clip(value, low, high):
    return low if value < low else (high if value > high else value)


def _minimum(a, b):
    return b if b < a else a  # a plain comparison: builtin min() of two floats costs 3x more


def _maximum(a, b):
    return b if b > a else a


FLOATS = SimpleNamespace(
    name="floats",
    sqrt=math.sqrt, cos=math.cos, sin=math.sin, atan2=math.atan2, hypot=math.hypot, exp=math.exp,
    log=math.log, floor=math.floor, abs=abs, minimum=_minimum, maximum=_maximum, clip=_clip, where=_where,
    logical_not=operator.not_, wrap_angle=wrap_angle, isfinite=math.isfinite, isnan=math.isnan, all=bool, any=bool,
    mod=operator.mod, index=lambda x, n: min(int(x), n - 1), take=operator.getitem,
    pair=lambda a, b: (a, b), where_pair=lambda c, v, pair: (v, v) if c else pair,
    pi=math.pi, nan=math.nan, inf=math.inf,
)
"""The functions on Python floats: one aircraft (the single env)."""

ARRAYS = SimpleNamespace(
    name="arrays",
    sqrt=np.sqrt, cos=np.cos, sin=np.sin, atan2=np.arctan2, hypot=np.hypot, exp=np.exp, log=np.log,
    floor=np.floor, abs=np.abs, minimum=np.minimum, maximum=np.maximum, clip=np.clip, where=np.where,
    logical_not=np.logical_not, wrap_angle=wrap_angle_array, isfinite=np.isfinite, isnan=np.isnan,
    all=lambda c: bool(np.all(c)), any=lambda c: bool(np.any(c)), mod=np.mod,
    index=lambda x, n: np.minimum(np.asarray(x).astype(np.intp), n - 1), take=operator.getitem,
    pair=lambda a, b: np.column_stack([a, b]), where_pair=lambda c, v, pair: np.where(np.asarray(c)[:, None], v, pair),
    pi=math.pi, nan=math.nan, inf=math.inf,
)
"""The same functions on numpy arrays, elementwise: N aircraft (the vector env)."""
