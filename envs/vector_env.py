"""N aircraft stepped together: a native ``gymnasium.vector.VectorEnv`` for every id.

``gymnasium.make_vec("TailSitter/Hover-v0", num_envs=N)`` (the ids' ``vector_entry_point``)
returns N aircraft in a :class:`tailsitter.envs.physics.fleet.Fleet`: one ``mujoco.batch.Batch.step`` per
control step moves them all, and observations, rewards, references and terminations are computed
in numpy over all N by the same code as the single env's, on arrays
(:class:`tailsitter.envs.flight_rules.FlightRules` and the task's methods with
:data:`tailsitter.envs.xp.ARRAYS`). Python loops over aircraft only where an aircraft resets (its
seeded draws) and for user-defined wind models.

Semantics (Gymnasium 1.x): batched spaces; ``autoreset_mode`` next-step (default), same-step or
disabled (then ``reset(options={"reset_mask": mask})``); ``reset(seed=s)`` seeds sub-env i with
``s + i``; ``info`` is a dict of arrays with ``_key`` masks (keys and units as the single env's);
``render()`` draws sub-env ``render_env``; actions of a shape other than ``(N, 2)`` or with NaN or
inf in a row raise ``ValueError`` naming the rows. Sub-env i seeded ``s + i`` flies as
``gymnasium.make(id)`` seeded ``s + i`` under the same actions, wind and sensor noise included:
the dynamics bit for bit in the air (to about 1e-15 in a step in ground contact, a crash),
observations and rewards to rounding (numpy's and Python's ``cos`` may differ in the last bit).
Arguments: those of :class:`tailsitter.envs.env.TailSitterEnv` (``randomization`` included), plus
``num_envs``, ``autoreset_mode``, ``render_env`` and ``nthread`` (threads of the batch; default:
the usable CPUs).
"""

from __future__ import annotations

import warnings
from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from tailsitter.envs.env_config import EnvConfig, make_env_config
from tailsitter.envs.flight_rules import FlightRules
from tailsitter.envs.frames import State, wrap_angle_array
from tailsitter.envs.physics.fleet import Fleet
from tailsitter.envs.physics.native_aero import Slots
from tailsitter.envs.physics.sim import Simulator
from tailsitter.envs.physics.actuators import write_actuators
from tailsitter.envs.randomization import Randomization, randomization_rng
from tailsitter.envs.tasks.base import STATE_KEYS
from tailsitter.envs.vector_info import copy_info, merge_rows, restrict_masks, with_masks
from tailsitter.envs.wind.batch import FleetWind
from tailsitter.envs.xp import ARRAYS

_NOISE_BLOCK = 256
"""Sensor-noise draws kept per sub-env (6 normals per observation, as the single env draws them)."""

_OUTPUT_COLUMNS = [0, 1, 5, 6, 7, 8, 9, 10]
"""Of the fleet's outputs (wind, wrench, the wing's alpha, airspeed, lift, drag): what ``info`` reads."""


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


def _columns(states: np.ndarray) -> State:
    """``(N, 6)`` states as a :class:`State` of ``(N,)`` columns (views)."""
    return State(*states.T)


class TailSitterVectorEnv(VectorEnv):
    """``num_envs`` tail-sitters flying one task together (see the module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, num_envs: int, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 render_env: int = 0, nthread: int | None = None, **env_kwargs: Any):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be one of {[m.value for m in AutoresetMode]}, "
                             f"got {autoreset_mode!r}") from None
        n = self.num_envs = int(num_envs)
        if isinstance(render_env, bool) or not isinstance(render_env, (int, np.integer)) or not 0 <= render_env < n:
            raise ValueError(f"render_env must be an index in [0, {n}), got {render_env!r}")
        # the same argument checks, defaults, spaces, task and wind as a single env's
        config = self.config = make_env_config(render_modes=tuple(self.metadata["render_modes"]), **env_kwargs)
        self.render_env = int(render_env)
        self.render_mode = config.render_mode
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode,
                         "render_fps": round(1.0 / config.control_dt)}
        self.task = config.task
        self.airframe = config.airframe
        self.rules = FlightRules(config)
        self.randomization = config.randomization
        self._randomized = self.randomization.active
        self._nominal = self.randomization.nominal_values(config.airframe.actuators)
        self.fleet = Fleet(config.airframe, n, config.physics_dt, config.frame_skip, config.integrator, nthread)
        self.wind = FleetWind(config.wind, n)
        self.dt = config.control_dt
        self.observation_layout = config.observation_layout
        self.single_observation_space = config.observation_space
        self.single_action_space = config.action_space
        self.observation_space = batch_space(config.observation_space, n)
        self.action_space = batch_space(config.action_space, n)
        self._low = np.array(config.action_low)
        self._high = np.array(config.action_high)
        self._held = config.turbulence == "hold"
        self._render_sim: Simulator | None = None
        self._renderer = None
        # per sub-env: generators (as the single env's), episode parameters, noise draws
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._random_rngs: list[np.random.Generator | None] = [None] * n
        self._noise_rngs: list[np.random.Generator | None] = [None] * n
        self._noise = np.zeros((n, _NOISE_BLOCK, 6))
        self._noise_i = np.zeros(n, dtype=np.intp)
        self._start = np.zeros((n, 6))
        self._episode: dict[str, np.ndarray] = {}
        self._drawn = {k: np.full(n, v) for k, v in self._nominal.items()}
        self._actuators = np.tile(config.airframe.actuators.slots(), (n, 1))  # per aircraft, Actuators.slots()
        self._nonideal = not config.airframe.actuators.ideal or bool(self.randomization.actuator_keys)
        self._window = np.zeros((n, 2, 2))  # sampled wind at t = 0 and t = dt of the episode
        self._next_wind = np.zeros((n, 2))
        self._steps = np.zeros(n, dtype=np.int64)
        self._hover_normalised = np.full(n, self.rules.hover_normalised(ARRAYS, config.airframe.mass))
        self._done = np.zeros(n, dtype=bool)
        self._obs = np.zeros((n, self.observation_layout.size))
        self._started = False

    def sub_env(self):
        """A new single env made exactly as each sub-env is (the same config): sub-env i seeded
        s + i flies as it does seeded s + i. For what needs one aircraft's env (a policy's
        ``from_env``, the viewers)."""
        from tailsitter.envs.env import TailSitterEnv

        return TailSitterEnv.from_config(self.config)

    def episode_value(self, key: str, i: int):
        """One entry of sub-env ``i``'s episode memory (``KeyError`` for a name the task has not)."""
        return self._episode[key][i]

    @property
    def episode(self) -> dict[str, np.ndarray]:
        """The task's memory of each sub-env's episode, ``(N,)`` arrays by name (a copy)."""
        return {k: v.copy() for k, v in self._episode.items()}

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
        given = self.config.initial_state(options or None)  # everything checked before anything changes
        info = self._reset_envs(ids, [seeds[i] for i in ids], given)
        self._done[ids] = False
        self._started = True
        return self._obs.copy(), info

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n, rules, task = self.num_envs, self.rules, self.task
        thrust_cmd, torque_cmd = rules.command(ARRAYS, *self._check_actions(actions))
        if self.autoreset_mode == AutoresetMode.DISABLED and self._done.any():
            raise RuntimeError(f"sub-envs {np.flatnonzero(self._done).tolist()} have ended; reset them with "
                               "reset(options={'reset_mask': mask}) first (autoreset_mode is disabled)")
        resetting = np.flatnonzero(self._done) if self.autoreset_mode == AutoresetMode.NEXT_STEP else np.zeros(0, int)
        reset_info = self._reset_envs(resetting, [None] * len(resetting), None) if len(resetting) else None
        thrust, torque, clipped = rules.clip(ARRAYS, thrust_cmd, torque_cmd)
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
        s = _columns(states)
        t = self.fleet.local_times().copy()
        ep = self._episode = self._rows(task.update_episode(ARRAYS, t, s, self._episode))
        if len(resetting):
            self._start_episodes(resetting, states[resetting])
            ep = self._episode
        outcome = rules.judge(ARRAYS, t, s, ep, self.fleet.contact_speeds(), thrust, torque, self._hover_normalised)
        obs = self._observations(t, s, ep, np.flatnonzero(active))
        if len(resetting):  # the rows of resetting envs are their reset observations
            obs[resetting] = self._obs[resetting]
        bad |= ~np.isfinite(obs).all(axis=1)
        terms = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for k, v in outcome.terms.items()}
        actuators = self.fleet.actuator_outputs()
        values = rules.info(ARRAYS, t, s, ep, (thrust_cmd, torque_cmd), (thrust, torque), clipped, self._outputs(),
                            outcome._replace(terms=terms), (actuators[:, 0], actuators[:, 1]))
        if bad.any():
            rules.mark_diverged(ARRAYS, values, bad)
            obs[bad] = self._obs[bad]
            rows = np.flatnonzero(bad)
            warnings.warn(f"tailsitter: sub-envs {rows.tolist()[:10]} diverged (non-finite state or observation; "
                          f"MuJoCo: {self.fleet.divergence_message or 'no warning'}); their episodes end with "
                          "info['diverged'] = True", RuntimeWarning, stacklevel=2)
        info = self._batched(values)
        if bad.any():  # their only reward term is the crash penalty
            for key in terms:
                info["reward_terms"]["_" + key] &= ~bad | (key == "crash")
        terminated = info["crashed"] | info["out_of_envelope"] | info["finished"] | bad
        rewards = sum(terms.values())
        truncated = ~terminated & (self._steps >= self.config.max_steps)
        keep = active & ~bad
        self._obs[keep] = obs[keep]
        self._sample_wind(None if not len(resetting) else np.flatnonzero(active), states)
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
        """An RGB frame of sub-env ``render_env`` (``render_mode="rgb_array"``; the env's camera)."""
        if self.render_mode != "rgb_array":
            return None
        config = self.config
        if self._render_sim is None:
            from tailsitter.envs.viewers.render import OffscreenRenderer

            self._render_sim = Simulator(config.airframe, config.wind, config.physics_dt, config.control_dt,
                                         config.integrator, config.turbulence)
            self._renderer = OffscreenRenderer(self._render_sim.model, config.width, config.height,
                                               camera=config.camera)
        i, sim = self.render_env, self._render_sim
        state = self.fleet.states()[i]
        sim.data.qpos[:], sim.data.qvel[:] = state[:3], state[3:]
        sim.plugin_state[: Slots.BINDING_START] = self.fleet.plugin_state([i])[0, : Slots.BINDING_START]
        mujoco.mj_kinematics(sim.model, sim.data)
        return self._renderer.render(sim.data)

    def __getstate__(self) -> dict:
        """Pickle and deepcopy fly on bit for bit (the fleet's batch is rebuilt from its state); a
        renderer's GL context is not copied: a copy renders with its own."""
        state = self.__dict__.copy()
        state["_render_sim"] = state["_renderer"] = None
        return state

    def close_extras(self, **kwargs):
        if self._render_sim is not None:
            self._renderer.close()
            self._render_sim = None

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

    def _rows(self, values: dict) -> dict[str, np.ndarray]:
        """A task's episode memory as ``(N,)`` arrays (constants broadcast)."""
        n = self.num_envs
        return {k: v if isinstance(v, np.ndarray) and v.shape == (n,) else np.broadcast_to(v, (n,)).copy()
                for k, v in values.items()}

    def _start_episodes(self, ids: np.ndarray, starts: np.ndarray) -> None:
        """The task's memory of sub-envs ``ids`` starting at ``starts`` ``(k, 6)`` (θ wrapped)."""
        fresh = self.task.start_episode(ARRAYS, _columns(starts))
        for key, value in fresh.items():
            if key not in self._episode:
                self._episode[key] = np.zeros(self.num_envs, dtype=np.asarray(value).dtype)
            self._episode[key][ids] = value

    def _reset_envs(self, ids: np.ndarray, seeds: list, given: dict | None) -> dict:
        """New episodes for sub-envs ``ids``, drawn as each single env draws its own; their info."""
        ids = np.asarray(ids, dtype=np.intp)
        episodes = self._draw_episodes(ids, seeds, given)  # all drawn and checked before any write
        noise = self.config.sensor_noise
        for i, state, drawn, wind_seed, noise_seed in episodes:
            self._start[i] = [state[key] for key in STATE_KEYS]
            for key, value in drawn.items():
                self._drawn[key][i] = value
            self.wind.reset(i, np.random.default_rng(int(wind_seed)))
            self._noise_rngs[i] = np.random.default_rng(int(noise_seed))
            if noise is not None:
                self._noise[i] = self._noise_rngs[i].standard_normal((_NOISE_BLOCK, 6))
                self._noise_i[i] = 0
        if self._randomized and self.randomization.actuator_keys:
            for i, _, drawn, _, _ in episodes:
                self._actuators[i] = self.randomization.actuators(self.airframe.actuators, drawn).slots()
        if self._randomized and len(ids):
            af = self.airframe
            mass = af.mass * self._drawn["mass"][ids]
            self.fleet.set_mass(ids, mass, af.inertia_yy * self._drawn["inertia"][ids])
            # the effort term's reference: each aircraft's own hover thrust, as a single env of that airframe has
            self._hover_normalised[ids] = self.rules.hover_normalised(ARRAYS, mass)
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
        self._start_episodes(ids, start[ids])
        if len(ids):
            self._obs[ids] = self._observations(np.zeros(self.num_envs), _columns(start), self._episode, ids)[ids]
        return self._reset_info(ids, start)

    def _draw_episodes(self, ids: np.ndarray, seeds: list, given: dict | None) -> list[tuple]:
        """Each sub-env's start, randomisation and wind and noise seeds, drawn from its generators as
        a single env draws them, and checked; if one start is refused, every generator is restored
        (the sub-envs are left as they were) and the error raised."""
        saved = {i: (_saved_state(self._rngs[i]), _saved_state(self._random_rngs[i])) for i in ids.tolist()}
        episodes = []
        try:
            for i, seed in zip(ids.tolist(), seeds):
                if seed is not None or self._rngs[i] is None:
                    self._rngs[i], _ = seeding.np_random(seed)
                    self._random_rngs[i] = randomization_rng(seed)
                rng = self._rngs[i]
                wind_seed, noise_seed = rng.integers(0, 2**63 - 1, size=2)
                state = dict(given) if given is not None else self.task.sample_initial_state(rng)
                drawn = self.randomization.draw(self._random_rngs[i]) if self._randomized else self._nominal
                for key in STATE_KEYS:
                    state[key] = float(state[key]) + drawn[f"start_{key}"]
                self.config.check_start(state)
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
            if self._nonideal:
                write_actuators(block, self._actuators[ids])
            if self.wind.has_sampled:
                block[:, Slots.TURBULENCE_T] = (0.0, self.dt)
                block[:, Slots.TURBULENCE_0] = self._window[ids, 0]
                block[:, Slots.TURBULENCE_1] = self._window[ids, 0 if self._held else 1]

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
        self.fleet.set_turbulence(ids, t[rows], end[rows], start, start if self._held else sample)
        self._next_wind[rows] = sample

    # --- observations and info ---------------------------------------------------------------------

    def _observations(self, t: np.ndarray, s: State, ep: dict, ids: np.ndarray) -> np.ndarray:
        """Observations ``(N, size)`` from the true states ``s`` and times ``t``; the rows ``ids``
        take their next sensor-noise draw (the others are not meaningful with sensor noise)."""
        normals = None
        if self.config.sensor_noise is not None:
            for i in ids[self._noise_i[ids] == _NOISE_BLOCK]:  # a new block, every 256 steps of an env
                self._noise[i] = self._noise_rngs[i].standard_normal((_NOISE_BLOCK, 6))
                self._noise_i[i] = 0
            normals = np.zeros((self.num_envs, 6))
            normals[ids] = self._noise[ids, self._noise_i[ids]]
            self._noise_i[ids] += 1
            normals = normals.T
        measured = self.rules.measure(ARRAYS, s, normals)
        return np.column_stack(np.broadcast_arrays(*self.rules.observation(ARRAYS, t, measured, ep)))

    def _outputs(self) -> list[np.ndarray]:
        """The plugin's outputs per aircraft (:data:`tailsitter.envs.flight_rules.OUTPUT_FIELDS`)."""
        outputs = self.fleet.outputs()
        return [outputs[:, c].copy() for c in _OUTPUT_COLUMNS]

    def _batched(self, values: dict) -> dict:
        """``info`` values as ``(N, ...)`` arrays with Gymnasium's ``_key`` masks (all set)."""
        n = self.num_envs
        everyone = np.ones(n, dtype=bool)
        out = {}
        for key, value in values.items():
            if key == "reward_terms":
                out[key] = with_masks(value, everyone)
            elif key == "wind":
                out[key] = np.asarray(value, dtype=float)
            else:
                out[key] = np.broadcast_to(value, (n,)).copy()
        return with_masks(out, everyone)

    def _reset_info(self, ids: np.ndarray, start: np.ndarray) -> dict:
        """The info of sub-envs ``ids`` just reset, as rows of full-size arrays with masks."""
        n = self.num_envs
        zeros, flags = np.zeros(n), np.zeros(n, dtype=bool)
        states = self.fleet.states()
        states[:, 2] = wrap_angle_array(states[:, 2])
        states[ids] = start[ids]
        s = _columns(states)
        actuators = self.fleet.actuator_outputs()
        values = self.rules.info(ARRAYS, zeros, s, self._episode, (zeros, zeros), (zeros, zeros), flags,
                                 self._outputs(), self.rules.at_reset(flags), (actuators[:, 0], actuators[:, 1]))
        info = self._batched(values)
        mask = np.zeros(n, dtype=bool)
        mask[ids] = True
        info = with_masks({k: v for k, v in info.items() if not k.startswith("_")}, mask)
        info["reward_terms"] = {}
        if self._randomized:
            info["randomization"] = with_masks({k: v.copy() for k, v in self._drawn.items()}, mask)
            info["_randomization"] = mask.copy()
        return info
