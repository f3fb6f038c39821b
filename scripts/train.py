"""``tailsitter-train``: train a stable-baselines3 agent (PPO, SAC, TD3) on a tailsitter env.

Example::

    tailsitter-train --env hover --algo ppo --out runs/hover_ppo --export models/hover_ppo

The env (:mod:`tailsitter.scripts.train_envs`): by default the native batched vector env
(``gymnasium.make_vec``, ``--n-envs`` aircraft in one MuJoCo batch) through the SB3 adapter
:class:`tailsitter.controllers.sb3_vec_env.SB3VecEnv`, or ``--vec-env dummy|subproc`` single envs;
either way the config's observation entries dropped, actions in [-1, 1], under ``VecNormalize``.
PPO keeps the config's steps per update when ``--n-envs`` changes (``n_steps`` per worker scaled,
or ``--n-steps``). Evaluation runs ``--eval-episodes`` episodes at once on as many native sub-envs
(one env on the dummy/subproc paths). Callbacks: EvalCallback (the best model and its
normalisation statistics are kept), checkpoints (agents with their statistics), a tqdm progress bar.
Outputs in ``--out``: ``final/`` and ``best/`` agents (each ``meta.json`` + ``policy.json`` +
``policy.safetensors`` + ``vecnormalize.json``: data that cannot run code when read
(:mod:`tailsitter.controllers.agent_format`), loadable by
:func:`tailsitter.controllers.sb3_policy.load_sb3_policy`; meta.json records the vectorisation
used), ``checkpoints/<algo>_<steps>_steps/`` (agents too), ``monitor/``, ``eval/evaluations.npz``,
``training_curve.png``. Every agent folder and file is written under a temporary name and renamed
when complete. Interrupted (SIGINT or SIGTERM), the run saves the agent as it is in
``interrupted/`` and its curve, and exits 130 or 143. Hyper-parameters:
:mod:`tailsitter.scripts.rl_configs`.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.envs.viewers.output_files import INCOMPLETE
from tailsitter.controllers.agent_format import save_normalizer, save_policy
from tailsitter.controllers.sb3_policy import AGENT_FILES, META_FILE
from tailsitter.envs import ENV_ALIASES, ENV_TASKS
from tailsitter.scripts import cli, train_options
from tailsitter.scripts.cli import HelpFormatter
from tailsitter.scripts.rl_configs import ALGORITHMS, VEC_ENVS, TrainConfig, get_config  # noqa: F401  (public here too)
from tailsitter.scripts.train_curves import plot_training_curve, read_monitor  # noqa: F401  (public here too)
from tailsitter.scripts.train_envs import (  # noqa: F401  (SelectObservation, make_training_env: public here too)
    SelectObservation,
    agent_action_space,
    describe_vec_env,
    find_adapter,
    make_training_env,
    make_vec_env,
)


def _algorithm(name: str):
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[name]


def _hyperparams(config: TrainConfig) -> dict[str, Any]:
    """The algorithm's keyword arguments: the config's, with ``action_noise_std`` (TD3: 0.1 by
    default; SAC: none unless given) made a Gaussian action noise on the normalised action."""
    params = {k: (dict(v) if isinstance(v, dict) else v) for k, v in config.hyperparams.items()}
    std = params.pop("action_noise_std", 0.1 if config.algo == "td3" else None)
    if std is not None and "action_noise" not in params:
        from stable_baselines3.common.noise import NormalActionNoise

        params["action_noise"] = NormalActionNoise(np.zeros(2), float(std) * np.ones(2))
    return params


class HyperparameterError(ValueError):
    """The algorithm refused its hyper-parameters (raised before any step is trained)."""


def _build_model(config: TrainConfig, train_env, seed: int, verbose: int = 0, tensorboard=None):
    """The SB3 algorithm of ``config`` on ``train_env``; :class:`HyperparameterError` if it refuses them."""
    try:
        return _algorithm(config.algo)("MlpPolicy", train_env, seed=seed, device="cpu", verbose=verbose,
                                       tensorboard_log=None if tensorboard is None else str(tensorboard),
                                       **_hyperparams(config))
    except (TypeError, ValueError, AssertionError) as error:  # SB3 checks its arguments with asserts too
        raise HyperparameterError(f"{config.algo.upper()} refused the hyper-parameters: {error}") from None


def check_hyperparameters(config: TrainConfig, seed: int = 0) -> None:
    """Build the algorithm once on the training env, writing nothing (no monitor files, no
    folder): :class:`HyperparameterError` before any output exists when it refuses them."""
    from stable_baselines3.common.vec_env import VecNormalize

    env = make_vec_env(config, seed, None)
    try:
        if config.norm_obs or config.norm_reward:
            env = VecNormalize(env, norm_obs=config.norm_obs, norm_reward=config.norm_reward, clip_obs=config.clip_obs,
                               gamma=config.hyperparams.get("gamma", 0.99))
        _build_model(config, env, seed)
    finally:
        env.close()


def save_agent(model, vecnorm, directory: Path, meta: dict[str, Any]) -> Path:
    """Write the agent's data files (``policy.json``, ``policy.safetensors``, ``vecnormalize.json``
    if normalised, ``meta.json``) as the folder ``directory``, replaced as a whole once complete."""
    from tailsitter.envs.viewers.output_files import replace_directory

    def fill(folder: Path) -> None:
        save_policy(model.policy, meta["algo"], folder)
        if vecnorm is not None:
            save_normalizer(vecnorm, folder)
        (folder / META_FILE).write_text(json.dumps(meta, indent=2, default=str))

    return replace_directory(directory, fill)


def _make_callbacks(config, out: Path, train_env, eval_env, meta, n_envs: int, progress: bool):
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

    from tailsitter.envs.viewers.output_files import temporary_path

    evaluations_tmp = temporary_path(out / "eval" / "evaluations.npz")

    class SaveBestAgent(BaseCallback):
        """On a new best evaluation: save the agent with its normalisation statistics."""

        def _on_step(self) -> bool:
            parent = self.parent
            save_agent(self.model, train_env if config.norm_obs or config.norm_reward else None, out / "best",
                       {**meta, "timesteps": int(self.num_timesteps), "best_mean_reward": float(parent.best_mean_reward)})
            return True

    class SaveCheckpoint(BaseCallback):
        """Every ``checkpoint_freq`` steps: the agent, with its statistics, as ``checkpoints/<algo>_<steps>_steps/``."""

        def _on_step(self) -> bool:
            if self.n_calls % max(config.checkpoint_freq // n_envs, 1) == 0:
                steps = int(self.num_timesteps)
                save_agent(self.model, train_env if config.norm_obs or config.norm_reward else None,
                           out / "checkpoints" / f"{config.algo}_{steps}_steps", {**meta, "timesteps": steps})
            return True

    class PublishEvaluations(BaseCallback):
        """After each evaluation: ``eval/evaluations.npz``, written by EvalCallback under a temporary name, renamed."""

        def _on_step(self) -> bool:
            if evaluations_tmp.exists():
                os.replace(evaluations_tmp, out / "eval" / "evaluations.npz")
            return True

    class TqdmBar(BaseCallback):
        """tqdm progress bar over the environment steps (SB3's own bar needs ``rich``)."""

        def _on_training_start(self) -> None:
            from tqdm import tqdm

            self.bar = tqdm(total=self.locals["total_timesteps"], unit="step", desc=f"{config.algo} {config.env_id}",
                            dynamic_ncols=True, mininterval=1.0)

        def _on_step(self) -> bool:
            # never past the total (the total is whole updates: timesteps_trained)
            self.bar.update(min(self.training_env.num_envs, self.bar.total - self.bar.n))
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    evaluation = EvalCallback(
        eval_env,
        callback_on_new_best=SaveBestAgent(),
        callback_after_eval=PublishEvaluations(),
        n_eval_episodes=config.eval_episodes,
        eval_freq=max(config.eval_freq // n_envs, 1),
        log_path=str(out / "eval"),
        best_model_save_path=None,
        deterministic=True,
        verbose=0,
    )
    evaluation.log_path = str(evaluations_tmp)  # np.savez keeps a name ending in .npz
    callbacks = [evaluation, SaveCheckpoint()]
    if progress:
        callbacks.append(TqdmBar())
    return callbacks


def timesteps_trained(requested: int, n_envs: int, n_steps: int | None, algo: str) -> tuple[int, str | None]:
    """The env steps SB3 trains for ``requested``: whole rollouts of ``n_steps`` x ``n_envs`` for an
    on-policy algorithm (PPO, A2C: ``n_steps`` given), whole vector steps of ``n_envs`` otherwise;
    and a notice saying so when that is not ``requested`` (None when it is)."""
    per = n_envs * (n_steps or 1)
    total = -(-requested // per) * per
    if total == requested:
        return total, None
    unit = (f"{algo.upper()} updates of {per} steps ({n_steps} steps x {n_envs} envs)" if n_steps
            else f"steps of all {n_envs} envs at once")
    return total, f"--timesteps {requested} trains {total} steps: {total // per} whole {unit}"


def train(config: TrainConfig, out: str | Path, seed: int = 0, progress: bool = True, verbose: int = 0,
          tensorboard: str | Path | None = None, command: list[str] | None = None,
          family: str | None = None) -> dict[str, Any]:
    """Train one agent; returns the training record (also in ``out/final/meta.json``).

    ``tensorboard``: a folder for SB3's TensorBoard logs (needs the tensorboard package);
    ``command``: the command line recorded in ``meta.json``; ``family``: the agent config this run
    is one training seed of (``meta.json``'s ``family``: the benchmark aggregates a family's runs). The training env's sub-env ``i`` is
    seeded ``seed + i``, the evaluation's ``seed + 10000 + i``: train with seeds far from the
    benchmark's (0.. by default) so that it is flown on episodes the training never saw.
    """
    import stable_baselines3
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    out = Path(out)
    for sub in ("monitor", "eval", "checkpoints", "best", "final", "interrupted"):
        if (out / sub).exists():
            shutil.rmtree(out / sub)
    (out / "monitor").mkdir(parents=True, exist_ok=True)

    train_env = make_vec_env(config, seed, out / "monitor", monitor_suffix=f".{INCOMPLETE}-{os.getpid()}")
    # evaluation: all episodes at once on the native env; one env otherwise (as before)
    native = config.vec_env == "native"
    eval_env = make_vec_env(config, seed + 10_000, None, n_envs=config.eval_episodes if native else 1,
                            vec_env=config.vec_env if native else "dummy", training=False)
    normalise = config.norm_obs or config.norm_reward
    if normalise:
        gamma = config.hyperparams.get("gamma", 0.99)
        train_env = VecNormalize(train_env, norm_obs=config.norm_obs, norm_reward=config.norm_reward,
                                 clip_obs=config.clip_obs, gamma=gamma)
        eval_env = VecNormalize(eval_env, training=False, norm_obs=config.norm_obs, norm_reward=False,
                                clip_obs=config.clip_obs, gamma=gamma)
    vectorization = {"vec_env": config.vec_env, **describe_vec_env(train_env),
                     "eval": describe_vec_env(eval_env)["stack"]}

    probe = gym.make(config.env_id, **config.env_kwargs)
    base = probe.unwrapped
    space = agent_action_space(config, base.action_space)
    meta = {
        "algo": config.algo,
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        "task": base.task.name,
        "airframe": base.airframe.name,
        "control_dt": base.dt,
        "observation_names": list(base.observation_layout.names),
        "drop_observations": list(config.drop_observations),
        "action_bounds": [space.low.tolist(), space.high.tolist()],
        "seed": seed,
        "total_timesteps": config.total_timesteps,
        "train_env_kwargs": config.train_env_kwargs,
        "randomization": config.randomization,
        "vectorization": vectorization,
        "config": asdict(config),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "command": command,
        **({"family": family} if family else {}),
    }
    probe.close()

    try:
        model = _build_model(config, train_env, seed, verbose, tensorboard)
    except HyperparameterError:
        train_env.close()
        eval_env.close()
        raise
    total, notice = timesteps_trained(config.total_timesteps, train_env.num_envs, getattr(model, "n_steps", None),
                                      config.algo)
    if notice:
        print(f"tailsitter-train: note: {notice}", file=sys.stderr)
    meta["total_timesteps"], meta["requested_timesteps"] = total, config.total_timesteps
    if config.warm_start is not None:  # DAgger from the baseline first (scripts/warm_start.py)
        from tailsitter.scripts.warm_start import dagger

        meta["warm_start"] = dagger(model, train_env if normalise else None, config, config.warm_start,
                                    seed + 20_000, progress=progress)
    callbacks = _make_callbacks(config, out, train_env if normalise else None, eval_env, meta, train_env.num_envs, progress)
    if config.warm_start is not None:
        from tailsitter.scripts.warm_start import frozen_policy_callback

        callbacks.append(frozen_policy_callback(model, config.warm_start.value_warmup_steps))
    title = f"{config.algo.upper()} on {config.env_id} ({meta['airframe']})"
    start = time.perf_counter()
    try:
        model.learn(total_timesteps=total, callback=callbacks,
                    tb_log_name=f"{ENV_TASKS[config.env_id]}_{config.algo}")
    except KeyboardInterrupt:  # SIGINT or SIGTERM: keep the agent as it is, the logs, the curve
        wall = time.perf_counter() - start
        save_agent(model, train_env if normalise else None, out / "interrupted",
                   {**meta, "timesteps": int(model.num_timesteps), "wall_time_s": round(wall, 1), "interrupted": True})
        _finish_logs(out, title, train_env, eval_env)
        raise
    wall = time.perf_counter() - start

    record = {**meta, "timesteps": int(model.num_timesteps), "wall_time_s": round(wall, 1),
              "steps_per_s": round(model.num_timesteps / wall, 1)}
    adapter = find_adapter(train_env)
    if adapter is not None:  # time inside the training env's step (the rest: policy, update, callbacks)
        record["env_step_time_s"] = round(adapter.env_seconds + adapter.info_seconds, 1)
    save_agent(model, train_env if normalise else None, out / "final", record)
    best = out / "best" / META_FILE
    if best.is_file():  # add the wall time of the whole run to the best agent's record
        best_meta = json.loads(best.read_text())
        best.write_text(json.dumps({**best_meta, "run_wall_time_s": record["wall_time_s"]}, indent=2, default=str))
    record["curve"] = str(_finish_logs(out, title, train_env, eval_env))
    return record


def _finish_logs(out: Path, title: str, train_env, eval_env) -> Path:
    """Close the envs (their monitor files flushed), give the monitor files their final names and
    plot the training curve; the curve's path."""
    train_env.close()
    eval_env.close()
    marker = f".{INCOMPLETE}-{os.getpid()}"
    for path in (out / "monitor").glob(f"*{marker}.monitor.csv"):
        os.replace(path, path.with_name(path.name.replace(marker, "")))
    return plot_training_curve(out, title)


def export_agent(source: Path, destination: Path) -> Path:
    """Copy a saved agent's files to ``destination``, replaced as one folder once complete (no
    stale ``vecnormalize.json`` survives next to a new model)."""
    from tailsitter.envs.viewers.output_files import replace_directory

    def fill(folder: Path) -> None:
        for name in AGENT_FILES:
            if (source / name).is_file():
                shutil.copy2(source / name, folder / name)

    return replace_directory(destination, fill)


def build_parser() -> argparse.ArgumentParser:
    """The ``tailsitter-train`` argument parser (every option with its meaning and default)."""
    p = argparse.ArgumentParser(prog="tailsitter-train", description=__doc__.split("\n\n")[0], formatter_class=HelpFormatter,
                                epilog="Exit status: 0 trained, 2 bad arguments, 130 interrupted (Ctrl-C; the "
                                       "checkpoints and best agent so far stay in --out).")
    p.add_argument("--env", type=cli.env_id, default="TailSitter/Hover-v0",
                   help="env id or alias: " + ", ".join(ENV_ALIASES))
    p.add_argument("--algo", default="ppo", choices=ALGORITHMS, help="stable-baselines3 algorithm")
    p.add_argument("--timesteps", type=cli.positive_int, help="environment steps in total (default: the config's, "
                   "scripts/rl_configs.py)")
    p.add_argument("--n-envs", type=cli.positive_int, help="parallel workers: aircraft of the native vector env, "
                   "or single envs (default: the config's)")
    p.add_argument("--vec-env", choices=VEC_ENVS, help="native: one batched vector env (gymnasium.make_vec, "
                   "all aircraft in one MuJoCo batch); dummy/subproc: SB3's DummyVecEnv/SubprocVecEnv of single "
                   "envs (default: the config's, native)")
    p.add_argument("--n-steps", type=cli.positive_int, help="PPO: steps per worker per update (default: the "
                   "config's steps per update, n_steps x n_envs, divided over --n-envs)")
    p.add_argument("--eval-freq", type=cli.positive_int, help="evaluate every this many env steps (default: the config's)")
    p.add_argument("--eval-episodes", type=cli.positive_int, help="episodes per evaluation (default: the config's)")
    p.add_argument("--checkpoint-freq", type=cli.positive_int, help="checkpoint every this many env steps "
                   "(default: the config's)")
    train_options.add_arguments(p)
    p.add_argument("--thrust-range", nargs=2, type=float, metavar=("MIN", "MAX"), help="thrust [N] the agent's "
                   "action -1..1 spans, inside the env's bounds (default: the config's, else the env's bounds)")
    p.add_argument("--torque-range", nargs=2, type=float, metavar=("MIN", "MAX"), help="torque [N·m] the agent's "
                   "action -1..1 spans, inside the env's bounds (default: as --thrust-range)")
    p.add_argument("--drop-observations", nargs="*", metavar="NAME", help="observation entries (layout names) the "
                   "agent does not see (default: the config's, e.g. x z for hover)")
    p.add_argument("--tensorboard", metavar="DIR", help="write SB3's TensorBoard logs to DIR (needs the tensorboard "
                   "package; default: no logs)")
    p.add_argument("--seed", type=cli.non_negative_int, default=0, help="seed of the model and of worker i (seed + i); "
                   "the benchmark flies seeds 0.. by default: train with seeds far from them")
    p.add_argument("--out", help="output folder (default: runs/<task>_<algo>)")
    p.add_argument("--export", help="also copy the chosen agent to this folder, e.g. models/hover_ppo (default: no copy)")
    p.add_argument("--export-which", choices=("best", "final"), default="best",
                   help="which agent --export copies (best evaluation, or the last)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out run and --export agent")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--verbose", type=int, default=0, choices=(0, 1, 2), help="SB3 verbosity")
    return p


def run(argv: list[str] | None = None) -> dict[str, Any]:
    """``tailsitter-train`` as a Python call: returns the training record (``final/meta.json``).

    Bad arguments exit through argparse (status 2) before anything is trained.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        config = train_options.configure(args)
    except ValueError as error:
        parser.error(str(error))
    if args.tensorboard and train_options.tensorboard_problem():
        parser.error(train_options.tensorboard_problem())
    if args.tensorboard:
        problem = cli.output_dir_problem(args.tensorboard, True, "--tensorboard")
        if problem:
            parser.error(problem)
    short = ENV_TASKS[config.env_id]
    out = Path(args.out or os.path.join("runs", f"{short}_{config.algo}"))
    problems = [cli.output_dir_problem(out, args.overwrite, "--out")]
    if args.export:
        problems.append(cli.output_dir_problem(args.export, args.overwrite, "--export"))
    for problem in problems:
        if problem:
            parser.error(problem)
    try:
        check_hyperparameters(config, args.seed)
    except HyperparameterError as error:
        parser.error(f"--hp: {error}")
    try:
        record = train(config, out, seed=args.seed, progress=not args.no_progress, verbose=args.verbose,
                       tensorboard=args.tensorboard, command=["tailsitter-train", *(sys.argv[1:] if argv is None else argv)])
    except HyperparameterError as error:
        shutil.rmtree(out, ignore_errors=True)  # a fresh (or --overwrite) folder: nothing of value in it yet
        parser.error(f"--hp: {error}")
    print(f"trained {config.algo} on {config.env_id} ({config.vec_env}, {config.n_envs} envs): "
          f"{record['timesteps']} steps in {record['wall_time_s']} s ({record['steps_per_s']} steps/s); "
          f"agent in {out / 'final'}; curve {record['curve']}")
    if args.export:
        source = out / args.export_which
        if not (source / META_FILE).is_file():
            source = out / "final"
        dest = export_agent(source, Path(args.export))
        size = sum(f.stat().st_size for f in dest.iterdir()) / 1e6
        print(f"exported {source} -> {dest} ({size:.2f} MB)")
        record["exported"] = str(dest)
    return record


def main(argv: list[str] | None = None) -> int:
    """Console entry point: the exit status (0 trained, 2 bad arguments, 130 interrupted, 143 terminated)."""
    with cli.stop_signals():
        try:
            run(argv)
        except KeyboardInterrupt as error:
            return cli.report_interrupted("training stopped; the agent as it was is in the run's interrupted/ "
                                          "folder, the checkpoints and the best agent so far beside it", error)
    return 0


if __name__ == "__main__":
    sys.exit(main())
