"""N aircraft stepped together: a native ``gymnasium.vector.VectorEnv`` for every id.

``gymnasium.make_vec("TailSitter/Hover-v0", num_envs=N)`` (the ids' ``vector_entry_point``)
returns N aircraft in a :class:`tailsitter.envs.physics.fleet.Fleet`: one ``mujoco.batch.Batch.step`` per
control step moves them all, and observations, rewards, references and terminations are computed
in numpy over all N (:class:`tailsitter.envs.tasks.TaskBatch`). Python loops over aircraft only
where an aircraft resets (its seeded draws) and for user-defined wind models.

Semantics (Gymnasium 1.x): batched spaces; ``autoreset_mode`` next-step (default), same-step or
disabled (then ``reset(options={"reset_mask": mask})``); ``reset(seed=s)`` seeds sub-env i with
``s + i``; ``info`` is a dict of arrays with ``_key`` masks (keys and units as the single env's);
``render()`` draws sub-env ``render_env``; actions of a shape other than ``(N, 2)`` or with NaN or
inf in a row raise ``ValueError`` naming the rows. Sub-env i seeded ``s + i`` flies as
``gymnasium.make(id)`` seeded ``s + i`` under the same actions, wind and sensor noise included:
the dynamics bit for bit in the air (to about 1e-15 in a step in ground contact, a crash),
observations and rewards to rounding (numpy's and Python's ``cos`` may differ in the last bit). Arguments: those of :class:`tailsitter.envs.env.TailSitterEnv`, plus
``num_envs``, ``autoreset_mode``, ``randomization`` (:class:`tailsitter.envs.randomization.Randomization`
or a dict), ``render_env`` and ``nthread`` (threads of the batch; default: the usable CPUs).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from tailsitter.envs.env import TailSitterEnv
from tailsitter.envs.frames import wrap_angle_array
from tailsitter.envs.physics.fleet import Fleet
from tailsitter.envs.physics.native_aero import Slots
from tailsitter.envs.physics.sim import STATE_KEYS
from tailsitter.envs.randomization import Randomization, make_randomization, randomization_rng
from tailsitter.envs.vector_info import copy_info, mark_diverged, merge_rows, restrict_masks, with_masks
from tailsitter.envs.wind.batch import FleetWind

_NOISE_BLOCK = 256
"""Sensor-noise draws kept per sub-env (6 normals per observation, as the single env draws them)."""


def make_vector_env(num_envs: int = 1, **kwargs) -> TailSitterVectorEnv:
    """The ``vector_entry_point`` of the registered ids."""
    return TailSitterVectorEnv(num_envs=num_envs, **kwargs)


def _saved_state(rng: np.random.Generator | None) -> tuple:
    """A generator and its bit generator's state (a reset that is refused puts both back)."""
    return rng, None if rng is None else rng.bit_generator.state


def _restored(saved: tuple) -> np.random.Generator | None:
    rng, state = saved
    if rng is not None:
        rng.bit_generator.state = state
    return rng


class TailSitterVectorEnv(VectorEnv):
    """``num_envs`` tail-sitters flying one task together (see the module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, num_envs: int, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 randomization: Randomization | dict | None = None, render_env: int = 0, nthread: int | None = None,
                 **env_kwargs: Any):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be one of {[m.value for m in AutoresetMode]}, "
                             f"got {autoreset_mode!r}") from None
        n = self.num_envs = int(num_envs)
        # one single env: the same argument checks, defaults, spaces, task and wind; it also renders
        self.single = single = TailSitterEnv(**env_kwargs)
        if isinstance(render_env, bool) or not isinstance(render_env, (int, np.integer)) or not 0 <= render_env < n:
            raise ValueError(f"render_env must be an index in [0, {n}), got {render_env!r}")
        self.render_env = int(render_env)
        self.render_mode = single.render_mode
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode,
                         "render_fps": single.metadata["render_fps"]}
        self.randomization = make_randomization(randomization)
        self._randomized = self.randomization.active
        self._nominal = Randomization.nominal()
        if self.randomization.start:  # the randomised starts clear of the ground too
            z, lo, hi = single.task.start_bounds()
            widths = self.randomization.start
            single._ground.check_start_bounds(f"{single.task.name} with randomization.start {widths}",
                                              z - widths.get("z", 0.0), lo - widths.get("theta", 0.0),
                                              hi + widths.get("theta", 0.0))
        sim = single.sim
        self.fleet = Fleet(single.airframe, n, sim.physics_dt, sim.frame_skip, sim.integrator, nthread)
        self.wind = FleetWind(single.wind, n)
        self.tasks = single.task.batch(n)
        self.dt = sim.control_dt
        self.observation_layout = single.observation_layout
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(single.observation_space, n)
        self.action_space = batch_space(single.action_space, n)
        a = single.airframe
        self._low = np.array([a.thrust_min, -a.torque_max])
        self._high = np.array([a.thrust_max, a.torque_max])
        # per sub-env: generators (as the single env's), episode parameters, noise draws
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._random_rngs: list[np.random.Generator | None] = [None] * n
        self._noise_rngs: list[np.random.Generator | None] = [None] * n
        self._noise = np.zeros((n, _NOISE_BLOCK, 6))
        self._noise_i = np.zeros(n, dtype=np.intp)
        self._start = np.zeros((n, 6))
        self._drawn = {k: np.full(n, v) for k, v in Randomization.nominal().items()}
        self._window = np.zeros((n, 2, 2))  # sampled wind at t = 0 and t = dt of the episode
        self._next_wind = np.zeros((n, 2))
        self._steps = np.zeros(n, dtype=np.int64)
        self._hover_normalised = np.full(n, single._hover_normalised)
        self._done = np.zeros(n, dtype=bool)
        self._obs = np.zeros((n, self.observation_layout.size))
        self._started = False

    # --- Gymnasium API -------------------------------------------------------------------------

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        n = self.num_envs
        seeds = self._seeds(seed)
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            ids = np.arange(n)
        else:
            if not isinstance(mask, np.ndarray) or mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(f"options['reset_mask'] must be a numpy bool array of shape ({n},), got {mask!r}")
            ids = np.flatnonzero(mask)
        given = self.single._initial_state(options or None)  # everything checked before anything changes
        if given is not None:
            self.single._check_start(given)
        info = self._reset_envs(ids, [seeds[i] for i in ids], given)
        self._done[ids] = False
        self._started = True
        return self._obs.copy(), info

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        thrust_cmd, torque_cmd = self._check_actions(actions)
        single, n = self.single, self.num_envs
        if self.autoreset_mode == AutoresetMode.DISABLED and self._done.any():
            raise RuntimeError(f"sub-envs {np.flatnonzero(self._done).tolist()} have ended; reset them with "
                               "reset(options={'reset_mask': mask}) first (autoreset_mode is disabled)")
        resetting = np.flatnonzero(self._done) if self.autoreset_mode == AutoresetMode.NEXT_STEP else np.zeros(0, int)
        reset_info = self._reset_envs(resetting, [None] * len(resetting), None) if len(resetting) else None
        thrust = np.clip(thrust_cmd, self._low[0], self._high[0])
        torque = np.clip(torque_cmd, self._low[1], self._high[1])
        thrust[resetting] = torque[resetting] = 0.0
        bad = self.fleet.step(thrust, torque)
        active = np.ones(n, dtype=bool)
        active[resetting] = False
        if len(resetting):  # their episode starts at the reset state: this step is undone for them
            self._place(resetting)
            bad[resetting] = False
        self._steps[active] += 1
        states = self.fleet.last_states.copy()
        if len(resetting):
            states[resetting] = self._start[resetting]
        states[:, 2] = wrap_angle_array(states[:, 2])
        bad |= ~np.isfinite(states).all(axis=1)
        states[bad] = self._start[bad]  # finite numbers for the task; these envs end as diverged
        self.tasks.advance(states)
        if len(resetting):
            self.tasks.reset(resetting, states[resetting])
        t = self.fleet.local_times()
        crashed = self.fleet.contact_speeds() > single._touchdown_speed
        out = ~single.envelope.contains(states[:, 0], states[:, 1], states[:, 3], states[:, 4], states[:, 5])
        terminated = crashed | out
        truncated = ~terminated & (self._steps >= single._max_steps)
        terms = self.tasks.reward_terms(t, states, single.effort(thrust, torque, self._hover_normalised))
        terms["crash"] = np.where(terminated, -single.crash_penalty, 0.0)
        everyone = not len(resetting)
        ids = None if everyone else np.flatnonzero(active)
        if everyone:
            obs = self._observations(t, states, None)
        else:  # the rows of resetting envs are their reset observations
            obs = self._obs.copy()
            obs[ids] = self._observations(t, states, ids)
        bad |= ~np.isfinite(obs).all(axis=1)
        rewards = sum(terms.values())
        info = self._info(t, states, thrust_cmd, torque_cmd, thrust, torque, terms, crashed, out)
        if bad.any():
            mark_diverged(bad, obs, self._obs, rewards, terminated, truncated, info, self.single.crash_penalty)
        keep = active & ~bad
        self._obs[keep] = obs[keep]
        self._sample_wind(ids, states)
        if len(resetting):  # next-step autoreset: these return their reset observation and info
            rewards[resetting] = 0.0
            terminated[resetting] = truncated[resetting] = False
            merge_rows(info, reset_info, resetting)
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            ended = np.flatnonzero(done)
            final_info = restrict_masks(copy_info(info), done)
            info["final_obs"] = np.array([obs[i].copy() if done[i] else None for i in range(n)], dtype=object)
            info["_final_obs"] = done.copy()
            info["final_info"], info["_final_info"] = final_info, done.copy()
            merge_rows(info, self._reset_envs(ended, [None] * len(ended), None), ended)
            obs[ended] = self._obs[ended]
            done[:] = False
        self._done = done
        return obs, rewards, terminated, truncated, info

    def render(self):
        """An RGB frame of sub-env ``render_env`` (``render_mode="rgb_array"``; chase camera)."""
        if self.render_mode != "rgb_array":
            return None
        i, sim = self.render_env, self.single.sim
        state = self.fleet.states()[i]
        sim.data.qpos[:], sim.data.qvel[:] = state[:3], state[3:]
        sim.plugin_state[: Slots.BINDING_START] = self.fleet.plugin_state([i])[0, : Slots.BINDING_START]
        mujoco.mj_kinematics(sim.model, sim.data)
        return self.single.render()

    def close_extras(self, **kwargs):
        self.single.close()

    # --- checks ----------------------------------------------------------------------------------

    def _seeds(self, seed) -> list[int | None]:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(n)]
        seeds = list(seed)
        if len(seeds) != n:
            raise ValueError(f"seed must be None, an int or a list of {n} seeds, got a list of {len(seeds)}")
        return seeds

    def _check_actions(self, actions) -> tuple[np.ndarray, np.ndarray]:
        n = self.num_envs
        a = np.asarray(actions)
        if a.dtype.kind not in "iuf":
            raise TypeError(f"actions must be real numbers, (num_envs={n}, 2) = [thrust (N), torque (N·m)] per row, "
                            f"got dtype {a.dtype}")
        if a.shape != (n, 2):
            raise ValueError(f"actions must have shape (num_envs={n}, 2) = [thrust (N), torque (N·m)] per row, "
                             f"got shape {a.shape}")
        a = a.astype(np.float64)
        rows = np.flatnonzero(~np.isfinite(a).all(axis=1))
        if len(rows):
            raise ValueError(f"actions must be finite; rows {rows.tolist()[:10]} are not: {a[rows[:3]].tolist()}")
        return a[:, 0].copy(), a[:, 1].copy()

    # --- episodes ----------------------------------------------------------------------------------

    def _reset_envs(self, ids: np.ndarray, seeds: list, given: dict | None) -> dict:
        """New episodes for sub-envs ``ids``, drawn as each single env draws its own; their info."""
        ids = np.asarray(ids, dtype=np.intp)
        single = self.single
        episodes = self._draw_episodes(ids, seeds, given)  # all drawn and checked before any write
        for i, state, drawn, wind_seed, noise_seed in episodes:
            self._start[i] = [state[key] for key in STATE_KEYS]
            for key, value in drawn.items():
                self._drawn[key][i] = value
            self.wind.reset(i, np.random.default_rng(int(wind_seed)))
            self._noise_rngs[i] = np.random.default_rng(int(noise_seed))
            if single.sensor_noise is not None:
                self._noise[i] = self._noise_rngs[i].standard_normal((_NOISE_BLOCK, 6))
                self._noise_i[i] = 0
        if self._randomized and len(ids):
            af = single.airframe
            mass = af.mass * self._drawn["mass"][ids]
            self.fleet.set_mass(ids, mass, af.inertia_yy * self._drawn["inertia"][ids])
            # the effort term's reference: each aircraft's own hover thrust, as a single env of that airframe has
            hover = np.minimum(mass * af.gravity, af.thrust_max)
            self._hover_normalised[ids] = (hover - single._thrust_mid) / single._thrust_half
        if self.wind.has_sampled and len(ids):  # the turbulence of the first control step
            times = np.zeros(self.num_envs)
            self._window[ids, 0] = self.wind.sampled(times, self._start[:, :2], ids)[ids]
            times[ids] = self.dt
            self._window[ids, 1] = self.wind.sampled(times, self._start[:, :2], ids)[ids]
            self._next_wind[ids] = self._window[ids, 1]
        self._place(ids)
        self._steps[ids] = 0
        start = self._start.copy()
        start[:, 2] = wrap_angle_array(start[:, 2])
        self.tasks.reset(ids, start[ids])
        self._obs[ids] = self._observations(np.zeros(self.num_envs), start, ids)
        return self._reset_info(ids, start[ids])

    def _draw_episodes(self, ids: np.ndarray, seeds: list, given: dict | None) -> list[tuple]:
        """Each sub-env's start, randomisation and wind and noise seeds, drawn from its generators as
        a single env draws them, and checked; if one start is refused, every generator is restored
        (the sub-envs are left as they were) and the error raised."""
        single = self.single
        saved = {i: (_saved_state(self._rngs[i]), _saved_state(self._random_rngs[i])) for i in ids.tolist()}
        episodes = []
        try:
            for i, seed in zip(ids.tolist(), seeds):
                if seed is not None or self._rngs[i] is None:
                    self._rngs[i], _ = seeding.np_random(seed)
                    self._random_rngs[i] = randomization_rng(seed)
                rng = self._rngs[i]
                wind_seed, noise_seed = rng.integers(0, 2**63 - 1, size=2)
                state = dict(given) if given is not None else single.task.sample_initial_state(rng)
                drawn = self.randomization.draw(self._random_rngs[i]) if self._randomized else self._nominal
                for key in STATE_KEYS:
                    state[key] = float(state[key]) + drawn[f"start_{key}"]
                single._check_start(state)
                episodes.append((i, state, drawn, wind_seed, noise_seed))
        except Exception:
            for i, (rng, random_rng) in saved.items():
                self._rngs[i], self._random_rngs[i] = _restored(rng), _restored(random_rng)
            raise
        return episodes

    def _place(self, ids: np.ndarray) -> None:
        """Aircraft ``ids`` at their episode's start: state, clock 0, wind, aerodynamic scale."""

        def write(block):
            self.wind.write_plugin(block)
            block[:, Slots.WIND.start] += self._drawn["wind_x"][ids]
            block[:, Slots.WIND.start + 1] += self._drawn["wind_z"][ids]
            block[:, Slots.AERO_SCALE] = self._drawn["aero_scale"][ids]
            if self.wind.has_sampled:
                held = self.single.sim.turbulence == "hold"
                block[:, Slots.TURBULENCE_T] = (0.0, self.dt)
                block[:, Slots.TURBULENCE_0] = self._window[ids, 0]
                block[:, Slots.TURBULENCE_1] = self._window[ids, 0 if held else 1]

        self.fleet.reset_aircraft(ids, self._start[ids], write)

    def _sample_wind(self, ids: np.ndarray | None, states: np.ndarray) -> None:
        """The sampled wind over the next control step of aircraft ``ids`` (``None``: all; the others
        were just reset)."""
        if not self.wind.has_sampled or (ids is not None and not len(ids)):
            return
        t = self.fleet.local_times()
        end = t + self.dt
        sample = self.wind.sampled(end, states[:, :2], ids)
        rows = slice(None) if ids is None else ids
        sample = sample[rows]
        start = self._next_wind[rows]
        held = self.single.sim.turbulence == "hold"
        self.fleet.set_turbulence(ids, t[rows], end[rows], start, start if held else sample)
        self._next_wind[rows] = sample

    # --- observations and info ---------------------------------------------------------------------

    def _observations(self, t: np.ndarray, states: np.ndarray, ids: np.ndarray | None) -> np.ndarray:
        """Observations ``(len(ids), size)`` of sub-envs ``ids`` (``None``: all), from their true
        ``states`` and times ``t`` (full ``(N, ...)`` arrays), each with its next sensor-noise draw."""
        noise = self.single.sensor_noise
        if ids is None:
            if noise is not None:
                return self._observations(t, states, np.arange(self.num_envs))
            block = self.tasks.observation(t, states)
            th = states[:, 2]
            return np.concatenate([states[:, :2], np.cos(th)[:, None], np.sin(th)[:, None], states[:, 3:], block],
                                  axis=1)
        measured = states
        if noise is not None:
            for i in ids[self._noise_i[ids] == _NOISE_BLOCK]:  # a new block, every 256 steps of an env
                self._noise[i] = self._noise_rngs[i].standard_normal((_NOISE_BLOCK, 6))
                self._noise_i[i] = 0
            draws = self._noise[ids, self._noise_i[ids]]
            self._noise_i[ids] += 1
            sigma = np.array([noise.position, noise.position, noise.pitch, noise.velocity, noise.velocity,
                              noise.pitch_rate])
            measured = states.copy()
            measured[ids] = states[ids] + draws * sigma
            measured[ids, 2] = wrap_angle_array(measured[ids, 2])
        block = self.tasks.observation(t, measured, measured=noise is not None)[ids]
        m = measured[ids]
        th = m[:, 2]
        return np.column_stack([m[:, :2], np.cos(th), np.sin(th), m[:, 3:], block])

    def _info(self, t, states, thrust_cmd, torque_cmd, thrust, torque, terms, crashed, out) -> dict:
        outputs = self.fleet.outputs()  # (N, 11): wind, wrench, the wing's alpha, airspeed, lift, drag
        wind = outputs[:, 0:2].copy()
        alpha, airspeed = outputs[:, 5].copy(), outputs[:, 6].copy()
        lift, drag = np.hypot(outputs[:, 7], outputs[:, 8]), np.hypot(outputs[:, 9], outputs[:, 10])
        if not self.single._has_surfaces:  # no surfaces: the CoM's α and airspeed
            vx, vz = states[:, 3] - wind[:, 0], states[:, 4] - wind[:, 1]
            airspeed = np.hypot(vx, vz)
            alpha = np.where(airspeed > 0, wrap_angle_array(states[:, 2] - np.arctan2(vz, vx)), 0.0)
            lift = drag = np.zeros(self.num_envs)
        n = self.num_envs
        values = {
            "time": t.copy(), "thrust_cmd": thrust_cmd, "torque_cmd": torque_cmd, "thrust": thrust, "torque": torque,
            "action_clipped": (thrust != thrust_cmd) | (torque != torque_cmd), "wind": wind,
            "reward_terms": with_masks({k: np.asarray(v, dtype=float) for k, v in terms.items()}, np.ones(n, bool)),
            "tracking_error": self.tasks.tracking_error(t, states), "crashed": crashed, "out_of_envelope": out,
            "diverged": np.zeros(n, dtype=bool), "is_success": self.tasks.is_success(t, states),
            "alpha": alpha, "airspeed": airspeed, "lift": lift, "drag": drag,
        }
        return with_masks(values, np.ones(n, dtype=bool))

    def _reset_info(self, ids: np.ndarray, start: np.ndarray) -> dict:
        """The info of sub-envs ``ids`` just reset, as rows of full-size arrays with masks."""
        n = self.num_envs
        zeros = np.zeros(n)
        t = np.zeros(n)
        states = self.fleet.states()
        states[:, 2] = wrap_angle_array(states[:, 2])
        states[ids] = start
        info = self._info(t, states, zeros, zeros.copy(), zeros.copy(), zeros.copy(), {}, np.zeros(n, bool),
                          np.zeros(n, bool))
        mask = np.zeros(n, dtype=bool)
        mask[ids] = True
        info = with_masks({k: v for k, v in info.items() if not k.startswith("_")}, mask)
        info["reward_terms"] = {}
        if self._randomized:
            info["randomization"] = with_masks({k: v.copy() for k, v in self._drawn.items()}, mask)
            info["_randomization"] = mask.copy()
        return info
