"""The steering options of ``tailsitter-train``, parsed and checked before anything trains.

* ``--env-kwarg KEY=VALUE``: an argument of ``gymnasium.make`` for the env the agent is FOR
  (airframe, control period, task config fields such as ``duration`` or ``path``). Recorded in
  ``meta.json``'s ``env_kwargs``: the loaders and the benchmark build the agent's env with them.
* ``--train-env-kwarg KEY=VALUE``: an argument of the TRAINING env only (sensor noise, wind,
  reward or reset options): conditions the agent is trained under, recorded in ``meta.json``'s
  ``train_env_kwargs``, not part of the env the agent is flown and benchmarked on.
* ``--randomization KEY=LO,HI`` | ``start.KEY=HALF_WIDTH`` | a JSON object: the native vector
  env's per-aircraft randomisation of the training env
  (:class:`tailsitter.envs.randomization.Randomization`: mass, inertia, aero_scale factors [-],
  wind_x, wind_z [m/s], start-state half-widths [SI]).
* ``--hp NAME=VALUE``: a keyword argument of the stable-baselines3 algorithm, checked against
  its signature (``policy_kwargs`` entries are merged into the config's).

Values are Python literals (``ast.literal_eval``: numbers, strings, tuples, lists, dicts,
``None``, ``True``); a value that is not one is taken as a plain string (``airframe=casau``).
Every parser raises ``ValueError`` with a message naming the option; ``tailsitter-train`` turns
it into argparse's ``error:`` line (exit status 2).
"""

from __future__ import annotations

import ast
import inspect
import json
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import argparse

    from tailsitter.scripts.rl_configs import TrainConfig

IDENTITY_KWARGS = ("airframe", "control_dt", "frame_skip", "render_mode")
"""Env arguments that define which env an agent is for (the loader checks airframe and control
period): ``--env-kwarg`` only, never ``--train-env-kwarg``."""

NOT_HYPERPARAMETERS = ("self", "policy", "env", "seed", "device", "verbose", "tensorboard_log", "_init_setup_model")
"""Keyword arguments of an SB3 algorithm that ``tailsitter-train`` sets itself."""

EXTRA_HYPERPARAMETERS = {"td3": ("action_noise_std",), "sac": ("action_noise_std",)}
"""Hyper-parameters of ours: ``action_noise_std`` [normalised action] -> ``NormalActionNoise``."""


STEERING_OPTIONS: dict[str, tuple[str, str]] = {
    "--env-kwarg": ("KEY=VALUE", "argument of gymnasium.make for the env the agent is for (repeatable; Python "
                    "literals, else strings): airframe=casau, control_dt=0.01, duration=45, path=spline, "
                    "sensor_noise=casau, wind=\"{'type': 'constant', 'vx': 3}\"; recorded in meta.json, the "
                    "benchmark and the loaders build the agent's env with them (default: none)"),
    "--train-env-kwarg": ("KEY=VALUE", "argument of the training env only, on top of --env-kwarg (repeatable): "
                          "conditions to train under, e.g. sensor_noise=casau or a wind; evaluation and the "
                          "benchmark fly the agent's own env (default: none)"),
    "--randomization": ("SPEC", "per-aircraft randomisation of the training env, drawn at each reset (repeatable, "
                        "merged; native vector env only): mass=0.8,1.2, inertia=LO,HI, aero_scale=LO,HI (factors), "
                        "wind_x=-3,3, wind_z=LO,HI [m/s], start.vx=0.5 (half-width, SI), or a JSON object of those "
                        "fields (default: none)"),
    "--hp": ("NAME=VALUE", "hyper-parameter of the algorithm (repeatable; checked against its signature): "
             "learning_rate=3e-4, n_steps=256 (PPO: per worker), gamma=0.995, policy_kwargs=\"{'net_arch': "
             "[128, 128]}\" (merged into the config's); default: scripts/rl_configs.py"),
}
"""The repeatable steering options: flag -> (metavar, help)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the :data:`STEERING_OPTIONS` to ``tailsitter-train``'s parser (each repeatable)."""
    for flag, (metavar, text) in STEERING_OPTIONS.items():
        parser.add_argument(flag, action="append", metavar=metavar, help=text)


def literal(text: str) -> Any:
    """A Python literal (``3e-4``, ``(0.8, 1.2)``, ``{'type': 'constant', 'vx': 3}``, ``None``),
    or the text itself when it is not one (``casau``)."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        return text


def key_value(text: str, option: str) -> tuple[str, Any]:
    """``"KEY=VALUE"`` -> ``(KEY, literal(VALUE))``; ``ValueError`` naming ``option`` otherwise."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key.replace("_", "a").replace(".", "a").isalnum() or not value.strip():
        raise ValueError(f"{option}: expected KEY=VALUE (e.g. {option} duration=45), got {text!r}")
    return key, literal(value.strip())


def parse_env_kwargs(items: list[str] | None, option: str = "--env-kwarg",
                     forbidden: tuple[str, ...] = ()) -> dict[str, Any]:
    """Repeated ``KEY=VALUE`` items as a dict (a key given twice is refused)."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, value = key_value(item, option)
        if key in out:
            raise ValueError(f"{option}: {key!r} given twice")
        if key in forbidden:
            raise ValueError(f"{option}: {key!r} defines the env the agent is for; give it with --env-kwarg")
        out[key] = value
    return out


def parse_randomization(items: list[str] | None) -> dict[str, Any]:
    """``--randomization`` items merged into one :class:`~tailsitter.envs.randomization.Randomization`
    dict, checked by it: ``mass=0.8,1.2`` (a range), ``start.vx=0.5`` (a half-width) or a JSON object
    of the fields (``{"mass": [0.8, 1.2], "start": {"vx": 0.5}}``)."""
    from tailsitter.envs.randomization import make_randomization

    out: dict[str, Any] = {}
    for item in items or []:
        text = item.strip()
        if text.startswith("{"):
            try:
                spec = json.loads(text)
            except json.JSONDecodeError as error:
                raise ValueError(f"--randomization: not a JSON object ({error}): {text!r}") from None
            if not isinstance(spec, dict):
                raise ValueError(f"--randomization: expected a JSON object, got {text!r}")
            for key, value in spec.items():
                if key == "start" and isinstance(value, dict):
                    out.setdefault("start", {}).update(value)
                else:
                    out[key] = tuple(value) if isinstance(value, list) else value
            continue
        key, sep, value = text.partition("=")
        if not sep:
            raise ValueError(f"--randomization: expected KEY=LO,HI, start.KEY=HALF_WIDTH or a JSON object, got {item!r}")
        try:
            numbers = tuple(float(v) for v in value.split(","))
        except ValueError:
            raise ValueError(f"--randomization: {key}: expected numbers, got {value!r}") from None
        if key.startswith("start."):
            if len(numbers) != 1:
                raise ValueError(f"--randomization: {key} takes one half-width, got {value!r}")
            out.setdefault("start", {})[key[len("start."):]] = numbers[0]
        else:
            if len(numbers) != 2:
                raise ValueError(f"--randomization: {key} takes a range LO,HI, got {value!r}")
            out[key] = numbers
    try:
        make_randomization(out or None)
    except (TypeError, ValueError) as error:
        raise ValueError(f"--randomization: {error}") from None
    return out


def algorithm_parameters(algo: str) -> tuple[str, ...]:
    """The hyper-parameters ``--hp`` may set for ``algo``: its constructor's keyword arguments
    (less :data:`NOT_HYPERPARAMETERS`) and ours (:data:`EXTRA_HYPERPARAMETERS`)."""
    import stable_baselines3 as sb3

    cls = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]
    names = [n for n in inspect.signature(cls.__init__).parameters if n not in NOT_HYPERPARAMETERS]
    return tuple(names) + EXTRA_HYPERPARAMETERS.get(algo, ())


def parse_hyperparams(items: list[str] | None, algo: str) -> dict[str, Any]:
    """``--hp NAME=VALUE`` items, each name checked against ``algo``'s signature."""
    out = parse_env_kwargs(items, "--hp")
    if not out:
        return out
    known = algorithm_parameters(algo)
    unknown = sorted(set(out) - set(known))
    if unknown:
        raise ValueError(f"--hp: {algo.upper()} has no hyper-parameter {', '.join(map(repr, unknown))}; "
                         f"it takes {', '.join(known)}")
    if "policy_kwargs" in out and not isinstance(out["policy_kwargs"], dict):
        raise ValueError(f"--hp: policy_kwargs must be a dict literal, e.g. \"{{'net_arch': [128, 128]}}\", "
                         f"got {out['policy_kwargs']!r}")
    return out


def merge_hyperparams(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``overrides``; ``policy_kwargs`` merged key by key."""
    merged = {**base, **overrides}
    if "policy_kwargs" in overrides:
        merged["policy_kwargs"] = {**base.get("policy_kwargs", {}), **overrides["policy_kwargs"]}
    return merged


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any], train_env_kwargs: dict[str, Any],
                     randomization: dict[str, Any]) -> None:
    """Build the agent's env and one training aircraft once (the env checks every argument);
    ``ValueError`` naming the option at fault."""
    import gymnasium as gym

    if isinstance(env_kwargs.get("weights"), dict):
        raise ValueError("--env-kwarg: reward weights shape the training, not the env the agent is for (the "
                         "benchmark flies the task's own reward): give them with --train-env-kwarg weights=...")
    try:
        gym.make(env_id, **env_kwargs).close()
    except (TypeError, ValueError) as error:
        raise ValueError(f"--env-kwarg: {error}") from None
    if train_env_kwargs or randomization:
        from tailsitter.scripts.train_envs import with_reward_weights

        try:
            gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point", nthread=1,
                         randomization=randomization or None,
                         **with_reward_weights(env_id, {**env_kwargs, **train_env_kwargs})).close()
        except (TypeError, ValueError) as error:
            raise ValueError(f"--train-env-kwarg: {error}") from None


def configure(args: argparse.Namespace) -> TrainConfig:
    """The config of the parsed arguments: the task's (scripts/rl_configs.py) with every override,
    each checked (``ValueError`` naming the option)."""
    import gymnasium

    from tailsitter.scripts.rl_configs import get_config

    config = get_config(args.env, args.algo)
    overrides = {"total_timesteps": args.timesteps, "vec_env": args.vec_env, "eval_freq": args.eval_freq,
                 "eval_episodes": args.eval_episodes, "checkpoint_freq": args.checkpoint_freq}
    config = config.with_changes(**{k: v for k, v in overrides.items() if v is not None})
    env_kwargs = parse_env_kwargs(args.env_kwarg)
    train_env_kwargs = parse_env_kwargs(args.train_env_kwarg, "--train-env-kwarg",
                                                      forbidden=IDENTITY_KWARGS)
    randomization = parse_randomization(args.randomization)
    hp = parse_hyperparams(args.hp, config.algo)
    n_steps = args.n_steps
    if config.algo == "ppo" and "n_steps" in hp:
        if n_steps is not None:
            raise ValueError("give PPO's n_steps once: --n-steps or --hp n_steps=...")
        n_steps = hp.pop("n_steps")
        if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 1:
            raise ValueError(f"--hp: n_steps must be an integer >= 1, got {n_steps!r}")
    config = config.with_changes(env_kwargs={**config.env_kwargs, **env_kwargs},
                                 train_env_kwargs={**config.train_env_kwargs, **train_env_kwargs},
                                 randomization=randomization or config.randomization,
                                 hyperparams=merge_hyperparams(config.hyperparams, hp))
    if args.n_envs is not None or n_steps is not None:
        config = config.with_n_envs(args.n_envs or config.n_envs, n_steps=n_steps)
    if args.drop_observations is not None:
        names = gymnasium.make(config.env_id, **config.env_kwargs).unwrapped.observation_layout.names
        unknown = sorted(set(args.drop_observations) - set(names))
        if unknown:
            raise ValueError(f"--drop-observations: no entries {unknown} in the observation {tuple(names)}")
        config = config.with_changes(drop_observations=tuple(args.drop_observations))
    check_env_kwargs(config.env_id, config.env_kwargs, config.train_env_kwargs, config.randomization)
    return with_action_ranges(config, getattr(args, "thrust_range", None), getattr(args, "torque_range", None))


def with_action_ranges(config: TrainConfig, thrust: list[float] | None, torque: list[float] | None) -> TrainConfig:
    """``config`` with ``--thrust-range`` / ``--torque-range`` as its agent's action bounds (the
    other range the config's, else the env's); the bounds, given or the config's, are checked
    against the bounds of the env the agent is for."""
    if thrust is None and torque is None and config.action_bounds is None:
        return config
    import gymnasium

    from tailsitter.scripts.rl_configs import check_action_bounds
    from tailsitter.scripts.train_envs import agent_action_space

    env = gymnasium.make(config.env_id, **config.env_kwargs)
    space = env.action_space
    env.close()
    (t0, q0), (t1, q1) = config.action_bounds or (tuple(space.low.tolist()), tuple(space.high.tolist()))
    t0, t1 = thrust or (t0, t1)
    q0, q1 = torque or (q0, q1)
    flag = "--thrust-range/--torque-range" if thrust or torque else "the config's action_bounds (scripts/rl_configs.py)"
    try:
        config = config.with_changes(action_bounds=check_action_bounds(((t0, q0), (t1, q1))))
        agent_action_space(config, space)
    except ValueError as error:
        raise ValueError(f"{flag}: {error}; give --thrust-range and --torque-range inside the env's bounds") from None
    return config


def tensorboard_problem() -> str | None:
    """Why ``--tensorboard`` cannot log here (tensorboard not installed), or None."""
    import importlib.util

    if importlib.util.find_spec("tensorboard") is None:
        return "--tensorboard needs the tensorboard package, which is not installed (pip install tensorboard)"
    return None
