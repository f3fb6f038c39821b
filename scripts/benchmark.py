"""``tailsitter-benchmark``: every task x policy, K episodes with the same seeds, flight-control metrics.

Example::

    tailsitter-benchmark --tasks hover transition --episodes 20 --agents hover_ppo transition_ppo \
        --sweep wind mass aero noise --out results/benchmark
    tailsitter-benchmark --tasks hover --backend ray                        # a local Ray, a task per group
    tailsitter-benchmark --tasks hover --backend ray --ray-address ray://head:10001

Each baseline flies the tasks and airframes it declares (one printed line per (task, policy)
skipped), each agent the task it was trained on, the random floor every task. The K episodes of
one (task, policy, condition) fly together as one vector env of K aircraft (up to
``--batch-aircraft``, 50; more fly as batches of consecutive seeds, one after the other, so a large
run keeps finished batches when stopped; an SB3 agent's batched network call rounds differently
with another batch size, so its rows of more episodes than that may differ in the last digits from
one batch of K): aircraft ``k`` is reset with ``seed = base_seed + k`` and flies exactly as a single env
with that seed, so every policy meets the same initial states, gusts and noise samples
(``benchmarking/episodes.py``). Policies are built
on the NOMINAL env and fly the perturbed one of a sweep: a mass or aerodynamic sweep is a real
mismatch. ``--backend local`` flies the groups one after the other on this machine; ``--backend ray``
makes each group a Ray task (``--ray-address`` of a cluster whose workers have tailsitter installed;
without it, a local Ray of this run only is started and stopped: every server on 127.0.0.1, token
authentication on); the same seeds give the same tables on both.
Agents that are training runs of one config (``meta.json``'s ``family`` and ``seed``, written by
``python -m tailsitter.scripts.train_seeds``) are also aggregated over their training seeds
(``seeds.csv``, ``seeds_<task>.png``, a section of ``benchmark.md``): success and the IQM of the
continuous metrics with bootstrap intervals over runs and episodes (``benchmarking/seeds.py``). Agents run torch
on one thread (``--torch-threads``).
Statistics: Wilson 95 % intervals for rates (scipy), Student-t 95 % intervals for means over the
episodes where a metric is defined, clipped at 0 where it cannot be negative; a metric defined in no
episode is missing ("–", no bar), never zero. Units: SI, except on the ``pvtol`` airframe (Hauser's
normalised PVTOL), whose rows are labelled normalised (``units`` column, "norm." in the headers).
Outputs in ``--out``: ``benchmark.md``, ``summary.csv``, ``episodes.csv`` (a row appended as each
episode ends, to ``episodes.incomplete-<pid>.csv`` until the run ends, so a killed run keeps every
episode it flew and no file reads as complete), ``<task>_metrics.png`` and, with ``--sweep``,
``sweep_<task>_<sweep>.png``, and ``seeds.csv``, ``seeds_<task>.png`` for agents trained with several seeds, each
written under a temporary name and renamed when complete.
Agents saved as SB3 pickles load only with ``--trust-agent-code`` (unpickling runs their code).
Exit status: 0 done, 2 bad arguments, 130 interrupted (SIGINT), 143 terminated (SIGTERM); both
write the tables and plots of the episodes flown.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.envs import ENV_TASKS, resolve_env_id
from tailsitter.envs.viewers.output_files import write_text_atomically
from tailsitter.scripts import cli
from tailsitter.scripts.benchmarking import backends
from tailsitter.scripts.benchmarking.conditions import SWEEPS
from tailsitter.scripts.benchmarking.plots import plot_seeds, plot_sweep, plot_task
from tailsitter.scripts.benchmarking.policies import BASELINES, TASK_IDS, agent_labels
from tailsitter.scripts.benchmarking.report import EpisodeLog, markdown_table, write_csv
from tailsitter.scripts.benchmarking.seeds import aggregate_runs
from tailsitter.scripts.benchmarking.statistics import summarise

OUTPUT_PATTERNS = ("benchmark.md", "summary.csv", "seeds.csv", "episodes.csv", "*_metrics.png", "sweep_*.png",
                   "seeds_*.png")
"""The files a benchmark writes in ``--out`` (removed first under ``--overwrite``)."""


def _task_name(text: str) -> str:
    """argparse type of ``--tasks``: a task name, env id or alias -> the task name."""
    try:
        return ENV_TASKS[resolve_env_id(text)]
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def build_parser() -> argparse.ArgumentParser:
    """The ``tailsitter-benchmark`` argument parser (every option with its meaning and default)."""
    p = argparse.ArgumentParser(prog="tailsitter-benchmark", description=__doc__.split("\n")[0],
                                formatter_class=cli.HelpFormatter,
                                epilog="Exit status: 0 done, 2 bad arguments, 130 interrupted (Ctrl-C), 143 terminated "
                                       "(SIGTERM); after either, the outputs cover every episode flown.")
    p.add_argument("--tasks", nargs="+", type=_task_name, default=["hover", "transition"],
                   help="tasks to fly (names, env ids or aliases: " + ", ".join(TASK_IDS) + ")")
    p.add_argument("--baselines", nargs="*", default=list(BASELINES), choices=BASELINES,
                   help="baseline controllers (registry names; each flies the tasks and airframes it fits)")
    p.add_argument("--agents", nargs="*", default=None,
                   help="shipped agents by name, or saved agents by path (./my_agent, runs/hover/final) (default: every "
                        "shipped agent, tailsitter/models/*); each flies the task it was trained on")
    p.add_argument("--trust-agent-code", action="store_true",
                   help="also load agents saved as stable-baselines3 pickles (model.zip, vecnormalize.pkl): unpickling "
                        "RUNS ANY CODE they carry, so only for files you trust (default: refused)")
    p.add_argument("--episodes", "-K", type=cli.positive_int, default=20,
                   help="episodes per task and policy (flown together: K aircraft in one vector env)")
    p.add_argument("--seed", type=cli.non_negative_int, default=0, help="episode k is reset with seed + k")
    p.add_argument("--batch-aircraft", type=cli.positive_int, default=backends.CHUNK_AIRCRAFT,
                   help="the most episodes of a row flown at once; more fly as batches of consecutive seeds, one "
                        "after the other (an interrupt keeps the finished batches; give at least --episodes to fly "
                        "each row as one batch, as before this option)")
    p.add_argument("--sweep", nargs="*", default=[], choices=SWEEPS, help="robustness sweeps to run")
    p.add_argument("--sweep-episodes", type=cli.positive_int, help="episodes per sweep point (default: --episodes)")
    p.add_argument("--gust-direction", type=float, nargs=2, default=(0.0, 1.0), metavar=("DX", "DZ"),
                   help="world direction of the swept gust (up, as Casau run 2)")
    p.add_argument("--backend", choices=backends.BACKENDS, default="local",
                   help="local: this machine, one (task, policy, sweep point) after the other; ray: each of those "
                        "a Ray task")
    p.add_argument("--ray-address", metavar="ADDRESS",
                   help="the Ray cluster to join (e.g. ray://head:10001 or auto; --backend ray only; use token "
                        "authentication and a private network, README 'Ray'); default: start a local Ray for this run, "
                        "its servers on 127.0.0.1 with token authentication")
    p.add_argument("--ray-allow-no-auth", action="store_true",
                   help="start the local Ray even with RAY_AUTH_MODE=disabled (its servers then take any request "
                        "that reaches them; default: refused)")
    p.add_argument("--out", default="results/benchmark", help="output folder")
    p.add_argument("--overwrite", action="store_true", help="replace the results in a non-empty --out folder")
    p.add_argument("--torch-threads", type=cli.non_negative_int, default=1,
                   help="torch's threads for the agents' networks (0: torch's own default); the compute column is "
                        "measured with it")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _check_agents(parser: argparse.ArgumentParser, agents: list[str], explicit: bool,
                  trust_code: bool = False) -> list[str]:
    """Load every agent's files before anything flies (a broken or untrusted pickled agent is a usage error)."""
    from tailsitter.controllers.sb3_policy import AgentLoadError, agent_directory, load_agent_files

    try:
        import safetensors  # noqa: F401  (the agents' weights)
        import stable_baselines3  # noqa: F401
    except ImportError:
        if explicit and agents:
            parser.error("--agents needs stable-baselines3 (pip install 'tailsitter[rl]')")
        return []
    seen: dict[Path, str] = {}
    for agent in agents:
        try:
            directory = agent_directory(agent).resolve()
            load_agent_files(agent, trust_code=trust_code)
        except AgentLoadError as error:
            parser.error(f"--agents: {error}")
        if directory in seen:
            parser.error(f"--agents: {agent} and {seen[directory]} are the same agent")
        seen[directory] = agent
    return list(agents)


def _checked_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> tuple[argparse.Namespace, list[str]]:
    """The parsed arguments and the agents to fly, every check done (argparse ``error:``, exit 2)."""
    from tailsitter.controllers.sb3_policy import shipped_agents

    args = parser.parse_args(argv)
    if not all(math.isfinite(v) for v in args.gust_direction) or not any(args.gust_direction):
        parser.error(f"--gust-direction must be a finite non-zero vector, got {tuple(args.gust_direction)}")
    if args.ray_address is not None and args.backend != "ray":
        parser.error("--ray-address needs --backend ray")
    if args.backend != "ray" and args.ray_allow_no_auth:
        parser.error("--ray-allow-no-auth needs --backend ray")
    if args.backend == "ray":
        problem = backends.ray_problem(args.ray_address, args.ray_allow_no_auth)
        if problem:
            parser.error(problem)
    explicit = args.agents is not None
    agents = _check_agents(parser, list(args.agents) if explicit else list(shipped_agents()), explicit,
                           args.trust_agent_code)
    try:
        agent_labels(agents)
    except ValueError as error:
        parser.error(f"--agents: {error}")
    problem = cli.output_dir_problem(Path(args.out), args.overwrite, "--out")
    if problem:
        parser.error(problem)
    return args, agents


def run(argv: list[str] | None = None) -> dict[str, Any]:
    """``tailsitter-benchmark`` as a Python call: returns rows, records, notes, plots, out,
    ``interrupted`` (True after SIGINT or SIGTERM: the outputs then cover the episodes flown) and
    ``status`` (0, or 130/143 after SIGINT/SIGTERM).

    Bad arguments (unknown task, bad numbers, a broken or untrusted agent, an unwritable or
    non-empty ``--out``, Ray missing or not answering at ``--ray-address``) exit through argparse
    (status 2) before anything flies or is written. While it runs, SIGTERM is handled as SIGINT.
    """
    with cli.stop_signals() as stop:
        return _run(argv, stop)


def _run(argv: list[str] | None, stop: cli.StopSignals) -> dict[str, Any]:
    from tqdm import tqdm

    import os

    from tailsitter.controllers.sb3_policy import TORCH_THREADS_ENV

    parser = build_parser()
    args, agents = _checked_args(parser, argv)
    os.environ[TORCH_THREADS_ENV] = str(args.torch_threads)  # the loader reads it, here and in Ray's workers
    tasks = list(dict.fromkeys(args.tasks))
    groups, skipped = backends.plan_groups(tasks, args.baselines, agents, args.episodes, args.seed, args.sweep,
                                           args.sweep_episodes, tuple(args.gust_direction),
                                           chunk=args.batch_aircraft, trust_code=args.trust_agent_code)
    for line in skipped:
        print("skip:", line)
    started = False
    if args.backend == "ray":
        try:
            started = backends.start_ray(args.ray_address, args.ray_allow_no_auth)
        except (ConnectionError, RuntimeError, ValueError) as error:
            parser.error(f"--backend ray: Ray did not start or join {args.ray_address or 'a local Ray'} ({error})")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for pattern in OUTPUT_PATTERNS:  # --overwrite: no stale plot of an earlier run stays behind
        for old in out.glob(pattern):
            old.unlink()

    notes: list[str] = list(skipped)
    order = {(g.task, g.policy.label, g.condition.sweep, g.condition.value): g.index for g in groups}
    records: list[dict[str, Any]] = []
    log = EpisodeLog(out / "episodes.csv")

    bar = tqdm(total=sum(g.episodes for g in groups), desc=f"benchmark ({args.backend})", unit="ep",
               disable=args.no_progress, dynamic_ncols=True)

    def keep(record: dict[str, Any]) -> None:
        with stop.held():  # the row on disk and the record in the tables, or neither
            log.write(record)
            records.append(record)
        bar.update(1)

    fly = backends.run_ray if args.backend == "ray" else backends.run_local
    start = time.perf_counter()
    interrupted: BaseException | None = None
    try:
        for result in fly(groups, on_record=keep):
            notes += result.notes
    except KeyboardInterrupt as error:  # SIGINT, or SIGTERM (cli.Terminated)
        interrupted = error
        what = "SIGTERM" if cli.terminated(error, stop) else "Ctrl-C"
        notes.append(f"interrupted after {len(records)} episodes ({what}); the tables cover those only")
    finally:
        bar.close()
        log.close()
        backends.stop_ray(started)
    records.sort(key=lambda r: (order[(r["task"], r["policy"], r["sweep"], r["value"])], r["seed"]))
    rows, plots = write_outputs(out, records, notes, args.episodes, args.seed, args.sweep_episodes)
    for n in notes[len(skipped):]:
        print("note:", n)
    print(f"benchmark ({args.backend}): {len(records)} episodes in {time.perf_counter() - start:.1f} s -> "
          f"{out / 'benchmark.md'}, {out / 'summary.csv'}, {out / 'episodes.csv'}, {len(plots)} plots")
    return {"rows": rows, "records": records, "notes": notes, "plots": [str(p) for p in plots], "out": str(out),
            "interrupted": interrupted is not None,
            "status": 0 if interrupted is None else cli.interrupt_status(interrupted, stop),
            "terminated": interrupted is not None and cli.terminated(interrupted, stop)}


def write_outputs(out: Path, records: list[dict[str, Any]], notes: list[str], episodes: int, seed: int,
                  sweep_episodes: int | None = None) -> tuple[list[dict[str, Any]], list[Path]]:
    """``summary.csv``, ``seeds.csv`` (agents of several training seeds), ``benchmark.md`` and the
    plots of ``records`` in ``out``; the summary rows and the plots written."""
    rows = summarise(records)
    seed_rows = aggregate_runs(records)
    write_csv(out / "summary.csv", rows,
              fields=None if rows else ("task", "policy", "airframe", "units", "sweep", "value", "episodes"))
    if seed_rows:
        write_csv(out / "seeds.csv", seed_rows)
    write_text_atomically(out / "benchmark.md", markdown_table(rows, notes, episodes, seed, seed_rows, sweep_episodes))
    plots = [plot_task(out / f"{task}_metrics.png", task, rows) for task in dict.fromkeys(r["task"] for r in rows)]
    plots += [plot_sweep(out / f"sweep_{task}_{sweep}.png", task, sweep, rows)
              for task, sweep in dict.fromkeys((r["task"], r["sweep"]) for r in rows if r["sweep"] != "nominal")]
    plots += [plot_seeds(out / f"seeds_{task}.png", task, seed_rows, rows)
              for task in dict.fromkeys(r["task"] for r in seed_rows)]
    return rows, plots


TEXT_FIELDS = ("task", "policy", "family", "airframe", "units", "sweep")


def read_episodes(path: Path, rename: dict[str, str] | None = None) -> list[dict[str, Any]]:
    """The records of an ``episodes.csv`` (numbers as floats, ``seed`` and a run's
    ``training_seed`` as ints, empty cells NaN), policies renamed by ``rename``."""
    import csv

    rename = rename or {}
    records = []
    with Path(path).open(newline="") as f:
        for row in csv.DictReader(f):
            record: dict[str, Any] = {}
            for key, text in row.items():
                if key in TEXT_FIELDS:
                    record[key] = text
                elif key in ("seed", "training_seed"):
                    record[key] = int(text) if text not in ("", None) else ""
                else:
                    record[key] = float(text) if text not in ("", None) else math.nan
            record["policy"] = rename.get(record["policy"], record["policy"])
            records.append(record)
    return records


def merge(argv: list[str] | None = None) -> dict[str, Any]:
    """``python -m tailsitter.scripts.benchmark merge RUN... --out DIR [--rename OLD=NEW]``: the
    tables and plots of the episodes of several benchmark runs (their ``episodes.csv``), as one
    run's, without flying; a (task, policy, condition, seed) met twice is kept once (the first)."""
    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.benchmark merge",
                                     description=merge.__doc__.split("\n")[0], formatter_class=cli.HelpFormatter)
    parser.add_argument("runs", nargs="+", help="benchmark --out folders (each with its episodes.csv)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--rename", action="append", default=[], metavar="OLD=NEW",
                        help="label a policy of the runs anew (e.g. an earlier agent of a shipped name)")
    parser.add_argument("--overwrite", action="store_true", help="replace the results in a non-empty --out folder")
    args = parser.parse_args(argv)
    rename = {}
    for item in args.rename:
        old, sep, new = item.partition("=")
        if not sep or not old or not new:
            parser.error(f"--rename: expected OLD=NEW, got {item!r}")
        rename[old] = new
    sources = [Path(r) / "episodes.csv" for r in args.runs]
    for source in sources:
        if not source.is_file():
            parser.error(f"{source}: no such file (expected a benchmark's --out folder)")
    problem = cli.output_dir_problem(Path(args.out), args.overwrite, "--out")
    if problem:
        parser.error(problem)
    seen: set[tuple] = set()
    records = []
    for source in sources:
        for record in read_episodes(source, rename):
            key = (record["task"], record["policy"], record["sweep"], record["value"], record["seed"])
            if key not in seen:
                seen.add(key)
                records.append(record)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for pattern in OUTPUT_PATTERNS:
        for old in out.glob(pattern):
            old.unlink()
    from tailsitter.scripts.benchmarking.report import write_csv as _write_csv
    from tailsitter.scripts.benchmarking.episodes import episode_fields

    _write_csv(out / "episodes.csv", records, fields=episode_fields())
    nominal = sorted({r["seed"] for r in records if r["sweep"] == "nominal"})
    counts = {}
    for r in records:
        counts[(r["task"], r["policy"], r["sweep"], r["value"])] = counts.get((r["task"], r["policy"], r["sweep"],
                                                                              r["value"]), 0) + 1
    notes = [f"merged from {', '.join(map(str, args.runs))}" + (f"; renamed {rename}" if rename else "")]
    episodes = max((n for k, n in counts.items() if k[2] == "nominal"), default=0)
    sweep_episodes = max((n for k, n in counts.items() if k[2] != "nominal"), default=None)
    rows, plots = write_outputs(out, records, notes, episodes, nominal[0] if nominal else 0, sweep_episodes)
    print(f"merged {len(records)} episodes of {len(args.runs)} runs -> {out / 'benchmark.md'}, {len(plots)} plots")
    return {"rows": rows, "records": records, "out": str(out)}


def main(argv: list[str] | None = None) -> int:
    """Console entry point: the exit status (0 done, 2 bad arguments, 130 interrupted, 143 terminated)."""
    try:
        result = run(argv)
    except KeyboardInterrupt as error:  # while loading agents or writing the outputs
        return cli.report_interrupted("stopped before the results were written", error)
    if result["interrupted"]:
        return cli.report_interrupted(f"kept {len(result['records'])} episodes in {Path(result['out']) / 'episodes.csv'}"
                                      f"; tables and plots of those in {result['out']}",
                                      cli.Terminated() if result["terminated"] else KeyboardInterrupt())
    return 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["merge"]:
        merge(sys.argv[2:])
        sys.exit(0)
    sys.exit(main())
