"""The ``tailsitter-*`` console scripts: ``--version``, and the optional extras a command needs,
checked before its own module is imported (so before anything is created or flown).

A command whose arguments need an extra that is not installed (``tailsitter-train`` without
stable-baselines3, ``tailsitter-record --policy hover_ppo`` without it, ``tailsitter-benchmark
--backend ray`` without Ray) prints one ``error:`` line naming the extra and how to install it,
and exits with status 2, as argparse does for a bad argument. Each command's own ``main`` then
runs; ``python -m tailsitter.scripts.<name>`` runs the same ``main`` without this check.

The extras (``pyproject.toml``): ``rl`` (stable-baselines3, CPU torch, tensorboard, safetensors:
training, the shipped and saved agents), ``ray`` (``tailsitter-benchmark --backend ray``),
``docs`` (the API reference, ``make docs``), ``dev`` (the test suite).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Callable, Sequence

EXTRAS: dict[str, tuple[str, ...]] = {
    "rl": ("stable_baselines3", "torch", "safetensors"),
    "ray": ("ray",),
}
"""The modules each optional extra installs that the commands import."""


def version_line(prog: str) -> str:
    """``<prog> <version>`` (the installed tailsitter's)."""
    from tailsitter import __version__

    return f"{prog} {__version__}"


def missing_modules(extra: str) -> list[str]:
    """The modules of ``extra`` that cannot be imported here (found without importing them)."""
    missing = []
    for name in EXTRAS[extra]:
        try:
            if importlib.util.find_spec(name) is None:
                missing.append(name)
        except (ImportError, ValueError):
            missing.append(name)
    return missing


def _option_values(argv: Sequence[str], option: str) -> list[str] | None:
    """The values given to ``option`` (``--x v`` or ``--x=v``, up to the next option), or None."""
    values: list[str] | None = None
    for i, arg in enumerate(argv):
        if arg == option:
            values = values or []
            for value in argv[i + 1:]:
                if value.startswith("-"):
                    break
                values.append(value)
        elif arg.startswith(option + "="):
            values = (values or []) + [arg.split("=", 1)[1]]
    return values


def _record_needs(argv: Sequence[str]) -> list[tuple[str, str]]:
    from tailsitter.controllers.registry import POLICY_NAMES

    policy = _option_values(argv, "--policy")
    if policy and policy[-1] not in POLICY_NAMES:
        return [("rl", f"--policy {policy[-1]} (an SB3 agent)")]
    return []


def _benchmark_needs(argv: Sequence[str]) -> list[tuple[str, str]]:
    needs = []
    backend = _option_values(argv, "--backend")
    if backend and backend[-1] == "ray":
        needs.append(("ray", "--backend ray"))
    agents = _option_values(argv, "--agents")
    if agents:
        needs.append(("rl", "--agents (SB3 agents)"))
    return needs


COMMANDS: dict[str, tuple[str, Callable[[Sequence[str]], list[tuple[str, str]]]]] = {
    "tailsitter-record": ("tailsitter.scripts.record", _record_needs),
    "tailsitter-demo": ("tailsitter.scripts.demo", lambda argv: []),
    "tailsitter-benchmark": ("tailsitter.scripts.benchmark", _benchmark_needs),
    "tailsitter-train": ("tailsitter.scripts.train", lambda argv: [("rl", "training")]),
    "tailsitter-reproduce": ("tailsitter.scripts.reproduce_papers", lambda argv: []),
}
"""Console script -> (its module, what its arguments need: (extra, what needs it) pairs)."""


def run(prog: str, argv: Sequence[str] | None = None) -> int:
    """Run console script ``prog`` with ``argv`` (default ``sys.argv[1:]``): ``--version``, the
    extras check (exit 2 with one ``error:`` line), then its module's ``main``."""
    args = list(sys.argv[1:] if argv is None else argv)
    module, needs = COMMANDS[prog]
    if "--version" in args:
        print(version_line(prog))
        return 0
    if not ({"-h", "--help"} & set(args)):
        for extra, what in needs(args):
            missing = missing_modules(extra)
            if missing:
                print(f"usage: {prog} [-h] [--version] ...\n{prog}: error: {what} needs the '{extra}' extra "
                      f"({', '.join(missing)} not installed): pip install 'tailsitter[{extra}]'", file=sys.stderr)
                return 2
    return importlib.import_module(module).main(args)


def record() -> int:
    """``tailsitter-record``."""
    return run("tailsitter-record")


def demo() -> int:
    """``tailsitter-demo``."""
    return run("tailsitter-demo")


def benchmark() -> int:
    """``tailsitter-benchmark``."""
    return run("tailsitter-benchmark")


def train() -> int:
    """``tailsitter-train``."""
    return run("tailsitter-train")


def reproduce() -> int:
    """``tailsitter-reproduce``."""
    return run("tailsitter-reproduce")
