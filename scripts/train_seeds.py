"""Train an agent config with several seeds, plot its learning curves across them, and choose the shipped agent.

Example::

    python -m tailsitter.scripts.train_seeds hover_ppo --seeds 3 --out runs/seeds --ship models/hover_ppo

For the config ``NAME`` of :data:`tailsitter.scripts.rl_configs.AGENT_CONFIGS` (the shipped
agents' configs), each training seed of :data:`~tailsitter.scripts.rl_configs.TRAINING_SEEDS` (the
first ``--seeds``) is a run of ``tailsitter-train`` (the native vector env) in
``<out>/<NAME>/seed_<seed>/``; a run whose ``final/meta.json`` exists is kept, not trained again
(``--retrain`` trains it anew), so an interrupted series resumes. Each final agent's
``meta.json`` names its config (``family``) and seed: ``tailsitter-benchmark --agents
<out>/<NAME>/seed_*/final`` flies every run and aggregates them (IQM, stratified bootstrap).

The rule that picks the shipped agent, fixed before any run was looked at: every run's FINAL agent
(not the "best" of the 10-episode evaluations, which picks by noise) flies the config's task in
its nominal conditions on the selection seeds (:data:`~tailsitter.scripts.rl_configs.SELECTION_SEEDS`:
20000-20099, disjoint from the training seeds and from the benchmark's evaluation seeds, 40000 on);
the run with the highest success rate is chosen, ties broken by the lower mean tracking RMS, then
by the lower training seed. ``--ship DIR`` copies it there with the selection in its
``meta.json`` (``selected``).

Outputs in ``<out>/<NAME>/``: ``seeds.json`` (each run's seed, wall time, steps per second; the
selection flights and the choice), ``learning_curves.png`` (each seed's evaluations, and their
mean with the range across seeds).
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from tailsitter.scripts import cli, figures
from tailsitter.scripts.rl_configs import AGENT_CONFIGS, SELECTION_SEEDS, TRAINING_SEEDS, TrainConfig

SUMMARY = "seeds.json"
CURVES = "learning_curves.png"


def run_folder(out: Path, name: str, seed: int) -> Path:
    return Path(out) / name / f"seed_{seed}"


def _stamp_family(meta_path: Path, name: str) -> dict[str, Any]:
    """``meta.json`` with ``family`` (runs trained before it was recorded get it added)."""
    meta = json.loads(meta_path.read_text())
    if meta.get("family") != name:
        meta["family"] = name
        tmp = meta_path.with_name(meta_path.name + ".tmp")
        tmp.write_text(json.dumps(meta, indent=2, default=str))
        tmp.replace(meta_path)
    return meta


def train_runs(name: str, seeds: list[int], out: Path, config: TrainConfig | None = None, retrain: bool = False,
               progress: bool = False) -> list[dict[str, Any]]:
    """Train (or keep) the run of every seed; each run's record (seed, wall time, steps/s, folder)."""
    from tailsitter.scripts.train import train

    config = config or AGENT_CONFIGS[name]
    records = []
    for seed in seeds:
        folder = run_folder(out, name, seed)
        final = folder / "final" / "meta.json"
        if retrain or not final.is_file():
            if folder.exists():
                shutil.rmtree(folder)
            print(f"{name}: training seed {seed} ({config.total_timesteps} steps) -> {folder}", flush=True)
            train(config, folder, seed=seed, progress=progress, family=name,
                  command=["python", "-m", "tailsitter.scripts.train_seeds", name, "--seeds", str(len(seeds))])
        meta = _stamp_family(final, name)
        records.append({"seed": seed, "folder": str(folder), "timesteps": meta.get("timesteps"),
                        "wall_time_s": meta.get("wall_time_s"), "steps_per_s": meta.get("steps_per_s")})
        print(f"{name}: seed {seed}: {meta.get('timesteps')} steps in {meta.get('wall_time_s')} s", flush=True)
    return records


def evaluations(folder: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(timesteps, mean evaluation return, evaluation success rate or None) of one run."""
    data = np.load(Path(folder) / "eval" / "evaluations.npz")
    successes = data["successes"].mean(axis=1) if "successes" in data and data["successes"].size else None
    return data["timesteps"], data["results"].mean(axis=1), successes


def plot_learning_curves(name: str, runs: list[dict[str, Any]], path: Path) -> Path:
    """Each seed's deterministic evaluations (return and success) against env steps, and the mean
    over seeds with the range (min to max) across them, on the evaluation steps all runs share."""
    plt = figures.pyplot()
    fig, (ax_r, ax_s) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    curves = [(r["seed"], *evaluations(Path(r["folder"]))) for r in runs]
    for i, (seed, t, ret, success) in enumerate(curves):
        ax_r.plot(t, ret, color=f"C{i % 10}", alpha=0.5, linewidth=1, label=f"seed {seed}")
        if success is not None:
            ax_s.plot(t, success, color=f"C{i % 10}", alpha=0.5, linewidth=1)
    n = min(len(c[1]) for c in curves)
    if n and len(curves) > 1:
        t = curves[0][1][:n]
        returns = np.array([c[2][:n] for c in curves])
        ax_r.plot(t, returns.mean(axis=0), color="k", linewidth=2, label=f"mean of {len(curves)} seeds")
        ax_r.fill_between(t, returns.min(axis=0), returns.max(axis=0), color="k", alpha=0.12, label="range")
        if all(c[3] is not None for c in curves):
            succ = np.array([c[3][:n] for c in curves])
            ax_s.plot(t, succ.mean(axis=0), color="k", linewidth=2)
            ax_s.fill_between(t, succ.min(axis=0), succ.max(axis=0), color="k", alpha=0.12)
    ax_r.set_ylabel("evaluation return (mean of its episodes)")
    ax_r.legend(fontsize=7, loc="lower right")
    ax_r.set_title(f"{name}: learning curves over {len(curves)} training seeds (deterministic evaluations)")
    ax_s.set_ylabel("evaluation success rate")
    ax_s.set_ylim(-0.05, 1.05)
    ax_s.set_xlabel("environment steps")
    for ax in (ax_r, ax_s):
        ax.grid(alpha=0.3)
    return figures.save(fig, path, dpi=120)


def select(name: str, runs: list[dict[str, Any]], first_seed: int = SELECTION_SEEDS[0],
           episodes: int = SELECTION_SEEDS[1]) -> dict[str, Any]:
    """Fly every run's final agent on the selection seeds (the benchmark's nominal flight) and apply
    the rule of the module docstring; the flights' numbers and the choice."""
    from tailsitter.envs import ENV_TASKS
    from tailsitter.scripts.benchmarking.backends import chunked
    from tailsitter.scripts.benchmarking.conditions import Condition
    from tailsitter.scripts.benchmarking.episodes import Group, fly_group
    from tailsitter.scripts.benchmarking.policies import select_policies

    task = ENV_TASKS[AGENT_CONFIGS[name].env_id]
    flown = []
    for r in runs:
        agent = str(Path(r["folder"]) / "final")
        spec = next(s for s in select_policies(task, (), [agent])[0] if s.name == agent)
        records = [rec for g in chunked(Group(0, task, spec, Condition(), episodes, first_seed))
                   for rec in fly_group(g).records]
        success = float(np.mean([rec["success"] for rec in records]))
        rms = float(np.mean([rec["tracking_rms"] for rec in records]))
        flown.append({"seed": r["seed"], "agent": agent, "episodes": len(records), "success": success,
                      "tracking_rms": rms})
        print(f"{name}: seed {r['seed']}: {100 * success:.0f} % success, tracking RMS {rms:.4g} on seeds "
              f"{first_seed}..{first_seed + episodes - 1}", flush=True)
    chosen = min(flown, key=lambda f: (-f["success"], f["tracking_rms"], f["seed"]))
    return {"rule": "highest success on the selection seeds, then lowest mean tracking RMS, then lowest training "
                    "seed; final agents", "seeds": [first_seed, first_seed + episodes - 1], "flights": flown,
            "chosen_seed": chosen["seed"], "chosen_agent": chosen["agent"]}


def ship(selection: dict[str, Any], destination: Path) -> Path:
    """Copy the chosen agent to ``destination`` (replaced as one folder), its ``meta.json`` with
    ``selected`` (the selection)."""
    from tailsitter.scripts.train import export_agent

    dest = export_agent(Path(selection["chosen_agent"]), Path(destination))
    meta_path = dest / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["selected"] = {k: v for k, v in selection.items() if k != "chosen_agent"}
    meta_path.write_text(json.dumps(meta, indent=2, default=str))
    return dest


def save_check(agent: Path, path: Path, seeds=(0, 1), every: int = 5) -> Path:
    """The agent's actions on every ``every``-th observation of the episodes of ``seeds`` (one by
    one and in one batched call) as an ``.npz`` (``observations``, ``actions``, ``batch_actions``):
    the reference ``tests/test_shipped_agents.py`` checks the shipped agent against."""
    import gymnasium as gym

    from tailsitter.controllers.sb3_policy import load_sb3_policy
    from tailsitter.envs.viewers.output_files import write_atomically
    from tailsitter.scripts.convert_agent import flown_observations

    meta = json.loads((Path(agent) / "meta.json").read_text())
    env = gym.make(meta["env_id"], **meta.get("env_kwargs", {}))
    try:
        policy = load_sb3_policy(agent, env)
        observations = flown_observations(policy, env, seeds, every)
    finally:
        env.close()
    actions = np.array([policy.predict(o)[0] for o in observations])
    batch = policy.predict_batch(observations)
    write_atomically(Path(path), lambda tmp: np.savez(tmp.open("wb"), observations=observations, actions=actions,
                                                      batch_actions=batch))
    return Path(path)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m tailsitter.scripts.train_seeds", description=__doc__.split("\n")[0],
                                formatter_class=cli.HelpFormatter)
    p.add_argument("name", choices=sorted(AGENT_CONFIGS), help="the agent config (scripts/rl_configs.py AGENT_CONFIGS)")
    p.add_argument("--seeds", type=cli.positive_int, default=3,
                   help=f"training seeds: the first N of {', '.join(map(str, TRAINING_SEEDS))}")
    p.add_argument("--timesteps", type=cli.positive_int, help="env steps per run (default: the config's)")
    p.add_argument("--out", default="runs/seeds", help="runs in OUT/NAME/seed_<seed>/")
    p.add_argument("--retrain", action="store_true", help="train every seed anew (default: keep finished runs)")
    p.add_argument("--no-select", action="store_true", help="train and plot only")
    p.add_argument("--ship", metavar="DIR", help="copy the chosen agent here (e.g. models/hover_ppo)")
    p.add_argument("--save-check", metavar="FILE", help="with --ship: the shipped agent's actions on seeds 0 and 1 "
                   "(every 5th observation) as .npz, e.g. tests/data/hover_ppo_actions.npz")
    p.add_argument("--progress", action="store_true", help="a progress bar per run")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.seeds > len(TRAINING_SEEDS):
        build_parser().error(f"--seeds: at most {len(TRAINING_SEEDS)}")
    config = AGENT_CONFIGS[args.name]
    if args.timesteps:
        config = config.with_changes(total_timesteps=args.timesteps)
    seeds = list(TRAINING_SEEDS[:args.seeds])
    out = Path(args.out)
    with cli.stop_signals():
        try:
            start = time.perf_counter()
            runs = train_runs(args.name, seeds, out, config, retrain=args.retrain, progress=args.progress)
            summary: dict[str, Any] = {"name": args.name, "runs": runs, "total_timesteps": config.total_timesteps}
            curves = plot_learning_curves(args.name, runs, out / args.name / CURVES)
            summary["learning_curves"] = str(curves)
            if not args.no_select:
                summary["selection"] = select(args.name, runs)
                if args.ship:
                    summary["shipped"] = str(ship(summary["selection"], Path(args.ship)))
                    if args.save_check:
                        summary["check"] = str(save_check(Path(args.ship), Path(args.save_check)))
            walls = [r["wall_time_s"] for r in runs if r.get("wall_time_s") is not None]
            summary["wall_time_s"] = {"per_run": walls, "mean": float(np.mean(walls)) if walls else math.nan}
            path = out / args.name / SUMMARY
            path.write_text(json.dumps(summary, indent=2, default=str))
            print(f"{args.name}: {len(runs)} runs, {time.perf_counter() - start:.0f} s; {path}, {curves}"
                  + (f"; chose seed {summary['selection']['chosen_seed']}" if "selection" in summary else ""))
        except KeyboardInterrupt as error:
            return cli.report_interrupted("stopped; the finished runs are kept and resume next time", error)
    return 0


if __name__ == "__main__":
    sys.exit(main())
