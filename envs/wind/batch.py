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
    """Dryden turbulence for N aircraft with the parameters of one :class:`DrydenTurbulence`."""

    def __init__(self, template: DrydenTurbulence, n: int):
        self.t = template  # discretisation constants
        self.n = n
        self._block = template._BLOCK
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._noise = np.zeros((n, self._block))
        self._i = np.zeros(n, dtype=np.intp)
        self._step = np.zeros(n, dtype=np.int64)
        self._xi = np.zeros(n)
        self._z1 = np.zeros(n)
        self._z2 = np.zeros(n)

    def reset(self, i: int, rng: np.random.Generator) -> None:
        """Aircraft ``i``'s episode: one integer drawn from ``rng`` seeds its filter, as in
        :meth:`DrydenTurbulence.reset`."""
        own = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
        self._xi[i], self._z1[i], self._z2[i] = own.standard_normal(3)
        self._noise[i] = own.standard_normal(self._block)
        self._rngs[i] = own
        self._i[i] = 0
        self._step[i] = 0

    def velocity(self, times: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """``(N, 2)`` wind at each aircraft's time (its filter advanced to step floor(t / dt)); with
        ``ids``, only those aircraft move and only their rows are meaningful."""
        t = self.t
        if ids is None:
            target = (times * t._inv_dt + 1e-6).astype(np.int64)
            if np.array_equal(target, self._step + 1):  # the common case: every filter one step on
                self._advance(slice(None), np.arange(self.n))
                return self._output()
            rows = np.arange(self.n)
        else:
            rows = np.asarray(ids, dtype=np.intp)
            target = (times[rows] * t._inv_dt + 1e-6).astype(np.int64)
        while True:
            move = target > self._step[rows]
            if not move.any():
                break
            ids_m = rows[move]
            self._advance(ids_m, ids_m)
        return self._output()

    def _advance(self, index, ids: np.ndarray) -> None:
        """One filter step of aircraft ``ids`` (``index``: the same rows, possibly as a slice)."""
        t = self.t
        k = self._i[index]
        if (k == self._block).any():  # a new block of normals, every 1024 steps of each aircraft
            for i in ids[k == self._block]:
                self._noise[i] = self._rngs[i].standard_normal(self._block)
                self._i[i] = 0
            k = self._i[index]
        n1, n2, n3 = self._noise[ids[:, None], k[:, None] + _NEXT_THREE].T
        self._i[index] = k + 3
        xi, z1, z2 = self._xi[index], self._z1[index], self._z2[index]  # views when index is a slice:
        new_xi = t._phi_u * xi + t._gain_u * n1                             # every new value is computed
        new_z1 = t._f11 * z1 + t._f12 * z2 + t._l11 * n2                    # before any is written
        new_z2 = t._f21 * z1 + t._f22 * z2 + t._l21 * n2 + t._l22 * n3
        self._xi[index], self._z1[index], self._z2[index] = new_xi, new_z1, new_z2
        self._step[index] += 1

    def _output(self) -> np.ndarray:
        t = self.t
        out = np.empty((self.n, 2))
        out[:, 0] = t._out_u * self._xi
        out[:, 1] = t._out_w1 * self._z1 + t._out_w2 * self._z2
        return out


class FleetWind:
    """The wind of ``n`` aircraft, each with a private copy of ``model``."""

    def __init__(self, model: WindModel, n: int):
        self.n = n
        self.plugin_wind: PluginWind = model.plugin_wind().limit_gusts(native_aero.MAX_GUSTS)
        # the components that draw from the wind generator, in reset order
        self._reset_order: list[WindModel] = list(model.components) if hasattr(model, "components") else [model]
        self._banks: dict[int, DrydenBank] = {}
        self._others: list[tuple[int, list[WindModel]]] = []
        for c in self.plugin_wind.sampled:
            if isinstance(c, DrydenTurbulence):
                self._banks[id(c)] = DrydenBank(c, n)
            else:
                self._others.append((id(c), [copy.deepcopy(c) for _ in range(n)]))
        self._next = np.zeros((n, 2))

    @property
    def has_sampled(self) -> bool:
        return bool(self.plugin_wind.sampled)

    def reset(self, i: int, rng: np.random.Generator) -> None:
        """Aircraft ``i``'s new episode: every component reset in order from ``rng``, as ``model.reset(rng)``."""
        others = dict(self._others)
        for c in self._reset_order:
            if id(c) in self._banks:
                self._banks[id(c)].reset(i, rng)
            elif id(c) in others:
                others[id(c)][i].reset(rng)
            else:
                c.reset(rng)  # deterministic: constant wind, gusts

    def sampled(self, times: np.ndarray, positions: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """``(N, 2)``: the sampled part at each aircraft's time [s] and position ``(N, 2)`` [m].

        Only the aircraft ``ids`` (default: all) are evaluated and their Dryden filters move on to
        their ``times``; the other rows are not meaningful.
        """
        banks = list(self._banks.values())
        if len(banks) == 1 and not self._others:
            return banks[0].velocity(times, ids)
        out = np.zeros((self.n, 2))
        for bank in banks:
            out += bank.velocity(times, ids)
        rows = range(self.n) if ids is None else np.asarray(ids).tolist()
        for _, copies in self._others:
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
            base = Slots.GUST + 4 * g
            block[:, base : base + 4] = (gust.amplitude * gust.direction[0], gust.amplitude * gust.direction[1],
                                         gust.start, gust.duration)
