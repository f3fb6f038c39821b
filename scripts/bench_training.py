"""PPO's training throughput: env steps per second and where the time goes, per vectorisation.

Each setup ``kind:N`` trains PPO with the task's hyper-parameters (:mod:`tailsitter.scripts.rl_configs`)
on ``N`` workers, built as ``tailsitter-train`` builds them (:func:`tailsitter.scripts.train_envs.make_vec_env`,
``VecNormalize`` on top, torch on one thread), for ``--timesteps`` env steps. Only the vectorisation
differs between setups: PPO's ``n_steps`` per worker is scaled so that every setup collects the
config's steps per update (128 x 64 = 8192 on Hover: 4096 x 2), hence the same number of updates,
minibatches and epochs per env step. No evaluation or checkpoints (``tailsitter-train`` adds them).

Wall time [s] of ``model.learn`` is split into:

* env: the base ``VecEnv``'s ``step`` (``DummyVecEnv`` of ``Monitor``-wrapped single envs, or
  ``VecMonitor`` over :class:`tailsitter.controllers.sb3_vec_env.SB3VecEnv`, whose own split
  between the vector env's ``step`` and the conversion of ``info`` is printed too);
* VecNormalize: its ``step`` minus the env's;
* rollout rest: the rest of PPO's rollout collection (policy forward passes on each step's
  observations, the rollout buffer, callbacks);
* update: everything else (PPO's gradient epochs on each rollout, logging).

    python -m tailsitter.scripts.bench_training [--timesteps 150000] [--setups dummy:2 native:64]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.scripts import cli
from tailsitter.scripts.cli import HelpFormatter
from tailsitter.scripts.rl_configs import VEC_ENVS, get_config


def setup_spec(text: str) -> tuple[str, int]:
    """argparse type: ``kind:N`` with ``kind`` one of :data:`VEC_ENVS` and ``N >= 1``."""
    kind, sep, count = text.partition(":")
    if not sep or kind not in VEC_ENVS:
        raise argparse.ArgumentTypeError(f"expected KIND:N with KIND one of {', '.join(VEC_ENVS)}, got {text!r}")
    try:
        n = int(count)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected KIND:N with N an integer >= 1, got {text!r}")
    return kind, n


def _timed(venv):
    """``venv`` with its ``step_wait`` timed: wall seconds accumulated in ``venv.step_seconds``."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class Timed(VecEnvWrapper):
        def __init__(self, inner):
            super().__init__(inner)
            self.step_seconds = 0.0

        def reset(self):
            return self.venv.reset()

        def step_wait(self):
            start = time.perf_counter()
            out = self.venv.step_wait()
            self.step_seconds += time.perf_counter() - start
            return out

    return Timed(venv)


def _callback(total: int, label: str, progress: bool):
    """Rollout-collection timer and progress bar."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Timer(BaseCallback):
        def __init__(self):
            super().__init__()
            self.rollout_seconds = 0.0
            self._start = 0.0
            self.bar = None

        def _on_training_start(self) -> None:
            if progress:
                from tqdm import tqdm

                self.bar = tqdm(total=total, unit="step", desc=label, dynamic_ncols=True, mininterval=1.0,
                                file=sys.stderr)

        def _on_rollout_start(self) -> None:
            self._start = time.perf_counter()

        def _on_rollout_end(self) -> None:
            self.rollout_seconds += time.perf_counter() - self._start

        def _on_step(self) -> bool:
            if self.bar is not None:
                self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            if self.bar is not None:
                self.bar.close()

    return Timer()


def measure(env: str, kind: str, n_envs: int, timesteps: int, seed: int = 0, progress: bool = True) -> dict[str, Any]:
    """One PPO run of ``timesteps`` env steps on ``n_envs`` workers of ``kind``; times in seconds."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from tailsitter.scripts.train_envs import find_adapter, make_vec_env

    torch.set_num_threads(1)
    config = get_config(env, "ppo").with_changes(vec_env=kind).with_n_envs(n_envs)
    base = _timed(make_vec_env(config, seed, None))
    gamma = config.hyperparams.get("gamma", 0.99)
    normalised = _timed(VecNormalize(base, norm_obs=config.norm_obs, norm_reward=config.norm_reward,
                                     clip_obs=config.clip_obs, gamma=gamma))
    model = PPO("MlpPolicy", normalised, seed=seed, device="cpu", verbose=0, **config.hyperparams)
    timer = _callback(timesteps, f"{kind}:{n_envs}", progress)
    cpu, start = time.process_time(), time.perf_counter()
    model.learn(total_timesteps=timesteps, callback=timer)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    steps = int(model.num_timesteps)
    env_s, vecnorm_s = base.step_seconds, normalised.step_seconds - base.step_seconds
    rollout_rest = timer.rollout_seconds - normalised.step_seconds
    record: dict[str, Any] = {
        "setup": f"{kind}:{n_envs}", "env_id": config.env_id, "n_envs": n_envs,
        "n_steps": config.hyperparams["n_steps"], "steps_per_update": config.steps_per_update,
        "timesteps": steps, "wall_s": wall, "cpu_s": cpu, "steps_per_s": steps / wall,
        "split_s": {"env": env_s, "vecnormalize": vecnorm_s, "rollout_rest": rollout_rest,
                    "update": wall - timer.rollout_seconds},
    }
    adapter = find_adapter(base)
    if adapter is not None:
        record["adapter_s"] = {"vector_env_step": adapter.env_seconds, "info_to_list": adapter.info_seconds}
        fleet = getattr(adapter.vector_env.unwrapped, "fleet", None)
        record["nthread"] = getattr(fleet, "nthread", None)
    normalised.close()
    return record


def format_table(records: list[dict[str, Any]]) -> str:
    """A Markdown table: steps/s and the split of the wall time (µs per env step and share)."""
    header = ("| setup | n_steps/worker | env steps | wall s | CPU s | env steps/s | env | VecNormalize | "
              "rollout rest (policy, buffer) | update |")
    lines = [header, "|---|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        cells = []
        for key in ("env", "vecnormalize", "rollout_rest", "update"):
            s = r["split_s"][key]
            cells.append(f"{1e6 * s / r['timesteps']:.0f} µs ({100 * s / r['wall_s']:.0f} %)")
        lines.append(f"| {r['setup']} | {r['n_steps']} | {r['timesteps']} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | "
                     f"{r['steps_per_s']:.0f} | " + " | ".join(cells) + " |")
    notes = []
    for r in records:
        if "adapter_s" in r:
            a = r["adapter_s"]
            notes.append(f"{r['setup']}: of env, the vector env's step {1e6 * a['vector_env_step'] / r['timesteps']:.1f} "
                         f"µs and info -> list {1e6 * a['info_to_list'] / r['timesteps']:.1f} µs per env step "
                         f"(batch threads: {r.get('nthread')})")
    return "\n".join(lines + notes)


RUN_TIME = "takes about 90 s at the defaults (2 setups of 150 k steps; measured on this 2-core machine, Dec 2026)"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m tailsitter.scripts.bench_training", description=__doc__.split("\n\n")[0],
                                formatter_class=HelpFormatter)
    cli.add_version(p)
    p.add_argument("--env", type=cli.env_id, default="TailSitter/Hover-v0", help="env id or alias")
    p.add_argument("--timesteps", type=cli.positive_int, default=150_000, help="env steps per setup")
    p.add_argument("--setups", type=setup_spec, nargs="+", default=[("dummy", 2), ("native", 64)],
                   metavar="KIND:N", help=f"vectorisations to measure, KIND one of {', '.join(VEC_ENVS)} "
                   "(default: dummy:2 native:64, today's default before the native env, and 64 aircraft)")
    p.add_argument("--seed", type=cli.non_negative_int, default=0, help="seed of PPO and of worker i (seed + i)")
    p.add_argument("--json", help="also write the records to this JSON file (default: none)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --json file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.json:
        problem = cli.output_file_problem(args.json, args.overwrite, "--json")
        if problem:
            parser.error(problem)
    cli.announce_run_time(parser.prog, RUN_TIME)
    load = os.getloadavg()
    records = []
    with cli.stop_signals():
        try:
            for kind, n in args.setups:
                records.append(measure(args.env, kind, n, args.timesteps, args.seed, not args.no_progress))
        except KeyboardInterrupt as error:
            return cli.report_interrupted("benchmark stopped", error)
    print(f"PPO on {args.env}, {args.timesteps} env steps per setup, torch threads 1, {os.cpu_count()} CPUs; "
          f"load average before {load[0]:.2f}, after {os.getloadavg()[0]:.2f}")
    print(format_table(records))
    if len(records) > 1:
        base = records[0]
        for r in records[1:]:
            print(f"{r['setup']}: {r['steps_per_s'] / base['steps_per_s']:.2f}x the env steps/s of {base['setup']}")
    if args.json:
        from tailsitter.envs.viewers.output_files import write_text_atomically

        write_text_atomically(args.json, json.dumps({"load_average": [load[0], os.getloadavg()[0]], "records": records},
                                                    indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
