"""``python -m tailsitter.scripts.convert_agent``: an agent saved as SB3 pickles -> data files.

Example::

    python -m tailsitter.scripts.convert_agent ./old_agent ./new_agent --trust-agent-code

Reads an agent folder of ``model.zip`` (+ ``vecnormalize.pkl``) + ``meta.json``, which
UNPICKLES THEM (runs any code they carry: convert only agents you trust, hence the required
``--trust-agent-code``), and writes ``meta.json``, ``policy.json``, ``policy.safetensors`` and
``vecnormalize.json`` (:mod:`tailsitter.controllers.agent_format`), which load without running
code. Then it checks the conversion: the pickled and the converted agent fly the observations of
``--check-episodes`` episodes of the agent's env (benchmark seeds 0, 1, ...; flown by the pickled
agent) and must give the same actions to ``--tolerance``; the largest difference is printed, and
``--save-check FILE`` keeps those observations and actions (an ``.npz`` of plain arrays).
Exit status: 0 converted and checked, 1 the check failed, 2 bad arguments, 130/143 interrupted.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.scripts import cli


def flown_observations(policy, env, seeds, every: int = 1) -> np.ndarray:
    """The raw observations of the episodes ``policy`` flies on ``env`` reset with ``seeds`` (every ``every``-th)."""
    observations = []
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        policy.reset()
        step = 0
        while True:
            if step % every == 0:
                observations.append(np.asarray(obs, dtype=np.float64))
            action, _ = policy.predict(obs)
            obs, _, terminated, truncated, _ = env.step(action)
            step += 1
            if terminated or truncated:
                break
    return np.array(observations)


def convert(source: Path, destination: Path) -> Path:
    """Write the data files of the pickled agent ``source`` to ``destination`` (replaced as one
    folder, :func:`~tailsitter.envs.viewers.output_files.replace_directory`)."""
    from tailsitter.controllers.agent_format import save_normalizer, save_policy
    from tailsitter.controllers.sb3_policy import META_FILE, VECNORMALIZE_FILE, load_agent_files
    from tailsitter.envs.viewers.output_files import replace_directory

    policy, _, meta, directory = load_agent_files(source, trust_code=True)
    stats = None
    if (directory / VECNORMALIZE_FILE).is_file():
        import pickle

        with (directory / VECNORMALIZE_FILE).open("rb") as f:
            stats = pickle.load(f)  # noqa: S301  (--trust-agent-code)

    def fill(folder: Path) -> None:
        shutil.copy2(directory / META_FILE, folder / META_FILE)
        save_policy(policy, meta["algo"], folder)
        if stats is not None:
            save_normalizer(stats, folder)

    return replace_directory(destination, fill)


def check(source: Path, destination: Path, episodes: int, every: int = 1) -> dict:
    """Fly the pickled agent on ``episodes`` seeded episodes of its env; the observations met,
    both agents' actions on them (``predict`` one by one, and ``predict_batch`` of all at once) and the largest difference."""
    import gymnasium as gym

    from tailsitter.controllers.sb3_policy import load_sb3_policy

    meta = json.loads((Path(destination) / "meta.json").read_text())
    env = gym.make(meta["env_id"], **meta.get("env_kwargs", {}))
    try:
        old = load_sb3_policy(source, env, trust_code=True)
        new = load_sb3_policy(destination, env)
        observations = flown_observations(old, env, range(episodes), every)
    finally:
        env.close()
    expected = np.array([old.predict(o)[0] for o in observations])
    expected_batch = old.predict_batch(observations)  # one network call: float32 rounding of its own
    single = np.array([new.predict(o)[0] for o in observations])
    batch = new.predict_batch(observations)
    difference = float(max(np.abs(single - expected).max(), np.abs(batch - expected_batch).max()))
    return {"observations": observations, "actions": expected, "batch_actions": expected_batch,
            "max_difference": difference}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m tailsitter.scripts.convert_agent", description=__doc__.split("\n\n")[0],
                                formatter_class=cli.HelpFormatter, epilog=__doc__.split("\n\n", 2)[2])
    cli.add_version(p)
    p.add_argument("source", help="the pickled agent's folder (model.zip, vecnormalize.pkl, meta.json)")
    p.add_argument("destination", help="the folder to write the converted agent to")
    p.add_argument("--trust-agent-code", action="store_true",
                   help="required: you trust the source agent (unpickling it runs any code it carries)")
    p.add_argument("--check-episodes", type=cli.positive_int, default=2, help="episodes flown to check the conversion")
    p.add_argument("--check-every", type=cli.positive_int, default=1, help="keep every this many observations")
    p.add_argument("--tolerance", type=cli.non_negative_float, default=1e-6, help="largest action difference [N, N·m]")
    p.add_argument("--save-check", metavar="FILE", help="write the observations and actions of the check (.npz)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing destination")
    return p


def main(argv: list[str] | None = None) -> int:
    from tailsitter.controllers.sb3_policy import AgentLoadError, agent_directory

    parser = build_parser()
    args = parser.parse_args(argv)
    if not args.trust_agent_code:
        parser.error("converting a pickled agent unpickles it, which runs any code it carries: pass "
                     "--trust-agent-code if you trust who made it")
    try:
        source = agent_directory(args.source)
    except AgentLoadError as error:
        parser.error(str(error))
    destination = Path(args.destination)
    if destination.resolve() == source.resolve():
        parser.error("destination must be another folder than the source")
    problem = cli.output_dir_problem(destination, args.overwrite, "destination")
    if problem:
        parser.error(problem)
    with cli.stop_signals():
        try:
            convert(source, destination)
            result = check(source, destination, args.check_episodes, args.check_every)
        except AgentLoadError as error:
            parser.error(str(error))
        except KeyboardInterrupt as error:
            return cli.report_interrupted("the conversion stopped (the destination is written as one folder, "
                                          "only when complete)", error)
    if args.save_check:
        from tailsitter.envs.viewers.output_files import write_atomically

        write_atomically(args.save_check, lambda tmp: np.savez(tmp.open("wb"), observations=result["observations"],
                                                               actions=result["actions"],
                                                               batch_actions=result["batch_actions"]))
    ok = result["max_difference"] <= args.tolerance
    print(f"{source} -> {destination}: {len(result['observations'])} observations of {args.check_episodes} episodes, "
          f"largest action difference {result['max_difference']:.3g} ({'ok' if ok else 'ABOVE'} {args.tolerance:g})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
