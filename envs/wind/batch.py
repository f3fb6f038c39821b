"""The wind of N aircraft, one wind model per aircraft, each seeded as a single env seeds its own.

Every aircraft has a private copy of the env's wind model. Constants and one-cosine gusts go
into its plugin state at its reset (the compiled step evaluates them); the sampled part is
evaluated once per control step for all aircraft together: Dryden turbulence by a vectorised
bank that reproduces :class:`tailsitter.envs.wind.DrydenTurbulence` bit for bit (the same
seed draw, the same normals in the same blocks, the same arithmetic), any other sampled model by
its own ``velocity`` (a loop over aircraft, for user-defined models only).

Times are each aircraft's own clock [s]; velocities [m/s], world frame.
"""

from __future__ import annotations

import copy

import numpy as np

from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.native_aero import Slots
from tailsitter.envs.wind import DrydenTurbulence, PluginWind, WindModel

_NEXT_THREE = np.arange(3)


class DrydenBank:
    """Dryden turbulence for N aircraft with the parameters of one :class:`DrydenTurbulence`: its
    :class:`~tailsitter.envs.wind.dryden.DrydenFilter` on arrays, one row per aircraft."""

    def __init__(self, template: DrydenTurbulence, n: int):
        self.filter = template.filter
        self.n = n
        self._block = self.filter.block
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._noise = np.zeros((n, self._block))
        self._i = np.zeros(n, dtype=np.intp)
        self._step = np.zeros(n, dtype=np.int64)
        self._xi = np.zeros(n)
        self._z1 = np.zeros(n)
        self._z2 = np.zeros(n)

    def reset(self, i: int, rng: np.random.Generator) -> None:
        """Aircraft ``i``'s episode, drawn from ``rng`` as :meth:`DrydenTurbulence.reset` draws it."""
        own, start, block = self.filter.episode(rng)
        self._xi[i], self._z1[i], self._z2[i] = start
        self._noise[i] = block
        self._rngs[i] = own
        self._i[i] = 0
        self._step[i] = 0

    def velocity(self, times: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """``(N, 2)`` wind at each aircraft's time (its filter advanced to step floor(t / dt)); with
        ``ids``, only those aircraft move and only their rows are meaningful."""
        if ids is None:
            target = self.filter.steps_at(times).astype(np.int64)
            if np.array_equal(target, self._step + 1):  # the common case: every filter one step on
                self._advance(slice(None), np.arange(self.n))
                return self._output()
            rows = np.arange(self.n)
        else:
            rows = np.asarray(ids, dtype=np.intp)
            target = self.filter.steps_at(times[rows]).astype(np.int64)
        while True:
            move = target > self._step[rows]
            if not move.any():
                break
            ids_m = rows[move]
            self._advance(ids_m, ids_m)
        return self._output()

    def _advance(self, index, ids: np.ndarray) -> None:
        """One filter step of aircraft ``ids`` (``index``: the same rows, possibly as a slice)."""
        k = self._i[index]
        if (k == self._block).any():  # a new block of normals, every 1024 steps of each aircraft
            for i in ids[k == self._block]:
                self._noise[i] = self._rngs[i].standard_normal(self._block)
                self._i[i] = 0
            k = self._i[index]
        n1, n2, n3 = self._noise[ids[:, None], k[:, None] + _NEXT_THREE].T
        self._i[index] = k + 3
        # every new value is computed before any is written (views when index is a slice)
        self._xi[index], self._z1[index], self._z2[index] = self.filter.step(
            self._xi[index], self._z1[index], self._z2[index], n1, n2, n3)
        self._step[index] += 1

    def _output(self) -> np.ndarray:
        out = np.empty((self.n, 2))
        out[:, 0], out[:, 1] = self.filter.output(self._xi, self._z1, self._z2)
        return out


class FleetWind:
    """The wind of ``n`` aircraft, each with a private copy of ``model``."""

    def __init__(self, model: WindModel, n: int):
        self.n = n
        self.plugin_wind: PluginWind = model.plugin_wind().limit_gusts(native_aero.MAX_GUSTS)
        sampled = self.plugin_wind.sampled
        self._banks: list[DrydenBank] = []
        self._others: list[list[WindModel]] = []  # user models: a copy per aircraft
        # every component in the order model.reset(rng) resets them, with what resets it here
        # (resolved once: no lookup by id(), which a deepcopy or pickle of this object would break)
        self._reset_order: list[tuple[str, object]] = []
        for c in (list(model.components) if hasattr(model, "components") else [model]):
            if any(c is m for m in sampled) and isinstance(c, DrydenTurbulence):
                self._banks.append(DrydenBank(c, n))
                self._reset_order.append(("bank", self._banks[-1]))
            elif any(c is m for m in sampled):
                self._others.append([copy.deepcopy(c) for _ in range(n)])
                self._reset_order.append(("copies", self._others[-1]))
            else:
                self._reset_order.append(("shared", c))  # deterministic: constant wind, gusts
        self._next = np.zeros((n, 2))

    @property
    def has_sampled(self) -> bool:
        """Some aircraft fly a sampled wind (Dryden turbulence, advanced once per control step)."""
        return bool(self.plugin_wind.sampled)

    def reset(self, i: int, rng: np.random.Generator) -> None:
        """Aircraft ``i``'s new episode: every component reset in order from ``rng``, as ``model.reset(rng)``."""
        for kind, handler in self._reset_order:
            if kind == "bank":
                handler.reset(i, rng)
            elif kind == "copies":
                handler[i].reset(rng)
            else:
                handler.reset(rng)

    def sampled(self, times: np.ndarray, positions: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """``(N, 2)``: the sampled part at each aircraft's time [s] and position ``(N, 2)`` [m].

        Only the aircraft ``ids`` (default: all) are evaluated and their Dryden filters move on to
        their ``times``; the other rows are not meaningful.
        """
        if len(self._banks) == 1 and not self._others:
            return self._banks[0].velocity(times, ids)
        out = np.zeros((self.n, 2))
        for bank in self._banks:
            out += bank.velocity(times, ids)
        rows = range(self.n) if ids is None else np.asarray(ids).tolist()
        for copies in self._others:
            for i in rows:
                out[i] += copies[i].velocity(float(times[i]), float(positions[i, 0]), float(positions[i, 1]))
        return out

    def write_plugin(self, block: np.ndarray) -> None:
        """Constants and gusts into plugin-state blocks ``(k, STATE_SIZE)`` of aircraft at reset."""
        w = self.plugin_wind
        block[:, Slots.WIND.start] = w.constant[0]
        block[:, Slots.WIND.start + 1] = w.constant[1]
        block[:, Slots.NGUST] = len(w.gusts)
        for g, gust in enumerate(w.gusts):
            block[:, native_aero.gust_slots(g)] = gust.plugin_row
