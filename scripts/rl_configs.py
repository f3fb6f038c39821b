"""Hyper-parameters of the RL agents, one readable dataclass per (task, algorithm).

The reward is the env's own (each task's config in ``envs/tasks/``, ``RewardWeights``), and
the benchmark reports it; a config may train under other weights or task options
(``train_env_kwargs``, e.g. a stronger position term for Hover), which ``meta.json`` records.
What is here is how the agent is trained: the algorithm and its hyper-parameters, the budget,
the vectorisation, the observation normalisation and which observation entries the agent sees.

Vectorisation: ``vec_env="native"`` (the default) trains on the batched
:class:`tailsitter.envs.vector_env.TailSitterVectorEnv` (``gymnasium.make_vec``, all aircraft in
one MuJoCo batch) through :class:`tailsitter.controllers.sb3_vec_env.SB3VecEnv`; ``"dummy"`` and
``"subproc"`` are SB3's ``DummyVecEnv`` / ``SubprocVecEnv`` of single envs. PPO's ``n_steps`` is
per worker: :meth:`TrainConfig.with_n_envs` keeps the steps per update (``n_steps * n_envs``) of
the config when the number of workers changes.

``drop_observations`` names entries of the env's observation layout (``envs/layout.py``) that
the agent does not see. Absolute position is dropped where the task block already carries the
error to the reference: the tasks are invariant to where the aircraft is, and an unbounded
``x`` (the transition flies 300 m) would make the running observation statistics drift.
:func:`tailsitter.controllers.sb3_policy.load_sb3_policy` applies the same selection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from tailsitter.envs import ENV_ALIASES, ENV_IDS  # noqa: F401  (the one table of ids and aliases)
from tailsitter.envs import resolve_env_id as _resolve_env_id

ALGORITHMS = ("ppo", "sac", "td3")
VEC_ENVS = ("native", "dummy", "subproc")


@dataclass(frozen=True)
class WarmStart:
    """DAgger from a baseline before RL (:mod:`tailsitter.scripts.warm_start`).

    Attributes:
        expert: the baseline's name (:func:`tailsitter.controllers.make_policy` of :mod:`tailsitter.controllers.registry`), e.g. ``"casau"``.
        rounds: DAgger rounds after the baseline's own (0: behaviour cloning only); in round
            ``k`` the baseline's action is taken at a share ``expert_decay**k`` of the steps (the
            β of Ross et al.), the agent's at the rest.
        episodes: episodes flown per round (in batches of the config's ``n_envs`` aircraft).
        epochs: passes over the aggregated data per round; ``batch_size`` samples per step,
            ``learning_rate`` of Adam.
        log_std: the policy's log standard deviation (agent units) when RL starts.
        value_warmup_steps: env steps of RL with the policy frozen (the critic learns first).
    """

    expert: str = "casau"
    rounds: int = 6
    expert_decay: float = 0.5
    episodes: int = 64
    epochs: int = 20
    batch_size: int = 2048
    learning_rate: float = 1e-3
    log_std: float = -1.6
    value_warmup_steps: int = 100_000

    def __post_init__(self) -> None:
        if not isinstance(self.expert, str) or not self.expert:
            raise ValueError(f"WarmStart.expert must be a baseline's name, got {self.expert!r}")
        for name in ("rounds", "value_warmup_steps"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 0):
                raise ValueError(f"WarmStart.{name} must be an integer >= 0, got {getattr(self, name)!r}")
        for name in ("episodes", "epochs", "batch_size"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 1):
                raise ValueError(f"WarmStart.{name} must be an integer >= 1, got {getattr(self, name)!r}")
        for name in ("learning_rate", "log_std"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"WarmStart.{name} must be finite, got {getattr(self, name)!r}")
        if not 0.0 <= self.expert_decay < 1.0:
            raise ValueError(f"WarmStart.expert_decay must be in [0, 1), got {self.expert_decay!r}")
        if not self.learning_rate > 0:
            raise ValueError(f"WarmStart.learning_rate must be > 0, got {self.learning_rate!r}")


@dataclass(frozen=True)
class TrainConfig:
    """How to train one agent on one env id.

    Attributes:
        env_id: Gymnasium id; ``env_kwargs`` go to ``gymnasium.make`` (airframe, control period, task
            options): the env the agent is for, recorded in ``meta.json`` and used by the loaders.
        train_env_kwargs: arguments of the training env only, on top of ``env_kwargs`` (sensor
            noise, wind...): conditions the agent trains under, not part of the env it is for.
        randomization: the native vector env's per-aircraft randomisation of the training env
            (:class:`tailsitter.envs.randomization.Randomization` fields; ``{}``: none).
        algo: ``"ppo"``, ``"sac"`` or ``"td3"``.
        total_timesteps: environment steps over all workers.
        n_envs: parallel workers (aircraft); ``vec_env``: ``"native"`` (one batched vector env),
            ``"dummy"`` (single envs in one process) or ``"subproc"`` (one process each).
        norm_obs, norm_reward: VecNormalize switches; ``clip_obs``: clip of the normalised obs.
        drop_observations: observation entries (layout names) hidden from the agent.
        action_bounds: ``((thrust_min, torque_min), (thrust_max, torque_max))`` [N, N·m]: the box the
            agent's [-1, 1]² is mapped onto, inside the env's action bounds (``None``: the env's).
            A narrower box gives the agent's exploration and resolution the scale of the task
            (Hauser's PVTOL hovers at a thrust of 1 in bounds of [-40, 120]).
        hyperparams: keyword arguments of the SB3 algorithm (``policy_kwargs`` included).
        eval_freq: evaluate every this many env steps (total over workers); ``eval_episodes`` each time.
        checkpoint_freq: save a checkpoint every this many env steps (total over workers).
        warm_start: PPO only: DAgger from a baseline before RL (:class:`WarmStart`; ``None``: none).
    """

    env_id: str
    algo: str
    total_timesteps: int
    n_envs: int = 2
    vec_env: str = "native"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    train_env_kwargs: dict[str, Any] = field(default_factory=dict)
    randomization: dict[str, Any] = field(default_factory=dict)
    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = 10.0
    drop_observations: tuple[str, ...] = ()
    action_bounds: tuple[tuple[float, float], tuple[float, float]] | None = None
    hyperparams: dict[str, Any] = field(default_factory=dict)
    eval_freq: int = 20_000
    eval_episodes: int = 10
    checkpoint_freq: int = 100_000
    warm_start: WarmStart | None = None

    def __post_init__(self) -> None:
        if self.algo not in ALGORITHMS:
            raise ValueError(f"unknown algorithm {self.algo!r}; expected one of {ALGORITHMS}")
        if self.warm_start is not None and (not isinstance(self.warm_start, WarmStart) or self.algo != "ppo"):
            raise ValueError(f"warm_start must be a WarmStart of a PPO config, got {self.warm_start!r} for {self.algo}")
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        if self.randomization and self.vec_env != "native":
            raise ValueError(f"per-aircraft randomization needs the native vector env (vec_env='native'), "
                             f"not {self.vec_env!r}")
        for name in ("total_timesteps", "n_envs", "eval_freq", "eval_episodes", "checkpoint_freq"):
            if not getattr(self, name) >= 1:
                raise ValueError(f"TrainConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.action_bounds is not None:
            object.__setattr__(self, "action_bounds", check_action_bounds(self.action_bounds))

    def with_changes(self, **changes: Any) -> TrainConfig:
        return replace(self, **changes)

    @property
    def steps_per_update(self) -> int | None:
        """PPO's rollout over all workers (``n_steps * n_envs``); ``None`` for off-policy algorithms."""
        n_steps = self.hyperparams.get("n_steps")
        return None if n_steps is None else int(n_steps) * self.n_envs

    def with_n_envs(self, n_envs: int, n_steps: int | None = None) -> TrainConfig:
        """This config on ``n_envs`` workers. PPO: ``n_steps`` per worker as given, or (``None``) the
        smallest that keeps at least this config's steps per update, ``ceil(n_steps * n_envs /
        new n_envs)`` (1024 x 2 -> 32 x 64). ``n_steps`` is refused for off-policy algorithms."""
        if isinstance(n_envs, bool) or not isinstance(n_envs, int) or n_envs < 1:
            raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
        rollout = self.steps_per_update
        if rollout is None:
            if n_steps is not None:
                raise ValueError(f"n_steps is a PPO hyper-parameter; {self.algo} has none")
            return replace(self, n_envs=n_envs)
        if n_steps is None:
            n_steps = -(-rollout // n_envs)
        elif isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 1:
            raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
        return replace(self, n_envs=n_envs, hyperparams={**self.hyperparams, "n_steps": n_steps})


def check_action_bounds(bounds: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    """``((thrust_min, torque_min), (thrust_max, torque_max))`` as floats, each minimum below its
    maximum; ``ValueError`` otherwise. (Whether the box fits the env's bounds is the env's to say:
    :func:`tailsitter.scripts.train_envs.agent_action_space`.)"""
    try:
        (t0, q0), (t1, q1) = bounds
        low, high = (float(t0), float(q0)), (float(t1), float(q1))
    except (TypeError, ValueError):
        raise ValueError(f"action_bounds must be ((thrust_min, torque_min), (thrust_max, torque_max)), got {bounds!r}") from None
    if not all(math.isfinite(v) for v in low + high) or not (low[0] < high[0] and low[1] < high[1]):
        raise ValueError(f"action_bounds must be finite with each minimum below its maximum, got {bounds!r}")
    return low, high


# --- shared defaults -------------------------------------------------------------------------

_PPO = {
    "learning_rate": 3e-4,
    "n_steps": 1024,  # per worker: 2048 steps per update with 2 workers
    "batch_size": 256,
    "n_epochs": 10,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "clip_range": 0.2,
    "ent_coef": 0.0,
    "max_grad_norm": 0.5,
    "policy_kwargs": {"net_arch": {"pi": [64, 64], "vf": [64, 64]}, "log_std_init": -0.5},
}

_PPO_NATIVE = {**_PPO, "n_steps": 128, "batch_size": 1024}
"""PPO on 64 aircraft of the native vector env: 128 steps each per update (8192), minibatches of
1024, 10 epochs (80 gradient steps per update, as 2048 x 10 / 256 before, on 4x the samples):
tailsitter-train on Hover ran at 8.2 k env steps/s with it against 5.4 k with 32 steps each (the
update, not the env, takes most of the time)."""

_SAC = {
    "learning_rate": 3e-4,
    "buffer_size": 300_000,
    "learning_starts": 5_000,
    "batch_size": 256,
    "tau": 0.005,
    "gamma": 0.99,
    "train_freq": 1,
    "gradient_steps": 1,
    "policy_kwargs": {"net_arch": [128, 128]},
}

_TD3 = {
    "learning_rate": 1e-3,
    "buffer_size": 300_000,
    "learning_starts": 5_000,
    "batch_size": 256,
    "gamma": 0.99,
    "train_freq": 1,
    "gradient_steps": 1,
    "policy_kwargs": {"net_arch": [128, 128]},
}

_POSITION = ("x", "z")

CONFIGS: dict[tuple[str, str], TrainConfig] = {
    # Hover (casau, 10 s = 500 steps).
    # models/hover_ppo: 3 M steps; the task's position and velocity terms 5x and 3x (the env's
    # weights left the agent 0.4 m off the point at the end, 64 % success on fresh seeds)
    ("TailSitter/Hover-v0", "ppo"): TrainConfig(
        "TailSitter/Hover-v0", "ppo", total_timesteps=2_500_000, n_envs=64, drop_observations=_POSITION,
        train_env_kwargs={"weights": {"position": 0.5, "velocity": 0.3}}, hyperparams=_PPO_NATIVE,
    ),
    ("TailSitter/Hover-v0", "sac"): TrainConfig(
        "TailSitter/Hover-v0", "sac", total_timesteps=60_000, norm_reward=False,
        drop_observations=_POSITION, hyperparams=_SAC, eval_freq=10_000,
    ),
    # Transition (pucci, 20 s = 1000 steps, ramp to 20 m/s; the default start: ±20 m, ±20°, ±2 m/s,
    # light turbulence). On 64 aircraft of the native env (the earlier agent: 2 workers of 2048
    # steps, 1.4 k steps/s), gamma 0.995 as before.
    ("TailSitter/Transition-v0", "ppo"): TrainConfig(
        "TailSitter/Transition-v0", "ppo", total_timesteps=1_000_000, n_envs=64, drop_observations=_POSITION,
        hyperparams={**_PPO_NATIVE, "gamma": 0.995},
    ),
    ("TailSitter/Transition-v0", "sac"): TrainConfig(
        "TailSitter/Transition-v0", "sac", total_timesteps=80_000, norm_reward=False,
        drop_observations=_POSITION, hyperparams=_SAC, eval_freq=10_000, eval_episodes=5,
    ),
    # Recovery (casau, any attitude; 10 s). Absolute altitude kept: the ground is 80 m below.
    # models/recovery_ppo: 3 M steps (every evaluation a success from 180 k on)
    ("TailSitter/Recovery-v0", "ppo"): TrainConfig(
        "TailSitter/Recovery-v0", "ppo", total_timesteps=1_500_000, n_envs=64, drop_observations=("x",),
        hyperparams=_PPO_NATIVE,
    ),
    ("TailSitter/Recovery-v0", "sac"): TrainConfig(
        "TailSitter/Recovery-v0", "sac", total_timesteps=100_000, norm_reward=False,
        drop_observations=("x",), hyperparams=_SAC, eval_freq=10_000,
    ),
    # Path following (Hauser's PVTOL, normalised units; 40 s = 2000 steps). The path block is
    # relative; the absolute position is kept because the path is fixed in the world.
    # models/path_following_ppo: 5 M steps. The agent's actions span thrust [-4, 8] and torque
    # [-8, 8] (the env's [-40, 120] and +-120 are sized for Consolini's controller, and the PVTOL
    # hovers at a thrust of 1: on them every agent flew bang-bang, 0.3 off the path); progress in
    # the path's direction only (either way, it learnt to swing about the lowest point), 20x the
    # env's and capped at a path speed of 0.5 (normalised); 4x the position term.
    ("TailSitter/PathFollowing-v0", "ppo"): TrainConfig(
        "TailSitter/PathFollowing-v0", "ppo", total_timesteps=5_000_000, n_envs=64, hyperparams=_PPO_NATIVE,
        action_bounds=((-4.0, -8.0), (8.0, 8.0)),
        train_env_kwargs={"progress_weight": 2.0, "progress_direction": 1, "progress_speed_cap": 0.5,
                          "weights": {"position": 4.0}},
    ),
    # Landing (casau, from level flight at 20 m to a pad 50-70 m ahead; up to 60 s = 3000 steps).
    # x, z dropped: the task block has the distance to the pad and the height above it. gamma
    # 0.995: the touchdown's outcome is seconds after the choices that decide it.
    ("TailSitter/Landing-v0", "ppo"): TrainConfig(
        "TailSitter/Landing-v0", "ppo", total_timesteps=8_000_000, n_envs=64, drop_observations=_POSITION,
        hyperparams={**_PPO_NATIVE, "gamma": 0.995},
    ),
    ("TailSitter/Landing-v0", "sac"): TrainConfig(
        "TailSitter/Landing-v0", "sac", total_timesteps=100_000, norm_reward=False,
        drop_observations=_POSITION, hyperparams=_SAC, eval_freq=20_000, eval_episodes=5,
    ),
    ("TailSitter/PathFollowing-v0", "sac"): TrainConfig(
        "TailSitter/PathFollowing-v0", "sac", total_timesteps=100_000, norm_reward=False,
        hyperparams=_SAC, eval_freq=20_000, eval_episodes=3,
    ),
}


CASAU_NOISE_5X = {"velocity": 0.5, "pitch": 0.008726646259971648, "pitch_rate": 0.004363323129985824}
"""5x Casau's sensor noise (VII-A: 0.1 m/s, 0.1°, 0.05 °/s), SI: what recovery_ppo_noise_trained trains under."""

AGENT_CONFIGS: dict[str, TrainConfig] = {
    "hover_ppo": CONFIGS[("TailSitter/Hover-v0", "ppo")],
    "hover_ppo_randomized": CONFIGS[("TailSitter/Hover-v0", "ppo")].with_changes(
        randomization={"mass": (0.8, 1.2), "aero_scale": (0.8, 1.2)}),
    "transition_ppo": CONFIGS[("TailSitter/Transition-v0", "ppo")],
    "recovery_ppo": CONFIGS[("TailSitter/Recovery-v0", "ppo")],
    "recovery_ppo_noise_trained": CONFIGS[("TailSitter/Recovery-v0", "ppo")].with_changes(
        train_env_kwargs={"sensor_noise": CASAU_NOISE_5X}),
    "path_following_ppo": CONFIGS[("TailSitter/PathFollowing-v0", "ppo")],
    "landing_ppo": CONFIGS[("TailSitter/Landing-v0", "ppo")],
}
"""The shipped agents' configs by agent name (``tailsitter/models/<name>``): what
``python -m tailsitter.scripts.train_seeds <name>`` trains over several seeds."""

TRAINING_SEEDS = (1_000_000, 1_100_000, 1_200_000, 1_300_000, 1_400_000)
"""Training seeds of the runs of a config, in the order they are trained (the first 3 by
default). Worker ``i`` of a run is seeded ``seed + i`` and its evaluation ``seed + 10000 + i``:
far from the selection seeds (:data:`SELECTION_SEEDS`) and the benchmark's evaluation seeds."""
SELECTION_SEEDS = (20_000, 100)
"""(first seed, episodes) on which the shipped agent of a config is chosen among its runs."""
EVALUATION_SEED = 40_000
"""First seed of the documented benchmark (fresh: no training or selection flew it)."""


GENERIC_PPO = TrainConfig("", "ppo", total_timesteps=1_000_000, n_envs=64, hyperparams=_PPO_NATIVE)
"""The config of a task that has none here (a user's registered task): PPO on 64 aircraft of the
native vector env with the shipped agents' hyper-parameters, 1 M steps (``--timesteps``)."""
GENERIC_SAC = TrainConfig("", "sac", total_timesteps=100_000, norm_reward=False, hyperparams=_SAC,
                          eval_freq=10_000)
"""SAC (and TD3) on a task without a config here."""


def resolve_env_id(name: str) -> str:
    """``"hover"`` -> ``"TailSitter/Hover-v0"``; a registered id passes through
    (:func:`tailsitter.envs.resolve_env_id`; ``"module:Id-v0"`` imports ``module`` first)."""
    return _resolve_env_id(name)


def get_config(env: str, algo: str) -> TrainConfig:
    """The config of ``algo`` on ``env`` (id or alias); TD3 takes SAC's budget with TD3 parameters.
    A registered task without a config here (a user's) gets :data:`GENERIC_PPO` / :data:`GENERIC_SAC`."""
    env_id = resolve_env_id(env)
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {ALGORITHMS}")
    base = "sac" if algo == "td3" else algo
    config = CONFIGS.get((env_id, base))
    if config is None:
        config = (GENERIC_PPO if base == "ppo" else GENERIC_SAC).with_changes(env_id=env_id)
    if algo == "td3":
        return config.with_changes(algo="td3", hyperparams=_TD3)
    return config
