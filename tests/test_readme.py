"""Every Python snippet of the README runs as written, as a user would paste it: in a fresh
interpreter, in an empty folder, after the snippets before it in the same section or subsection (a section's
snippets continue one another, as "In Python" does). The window snippet runs on a virtual display."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()

RUN_ELSEWHERE = {
    "Plain stable-baselines3 loads the model too": (
        "tests/test_cli_agents.py::test_plain_sb3_loading_as_in_the_readme_gives_the_same_action runs it and "
        "compares its actions with the shipped agent's"),
}
"""Snippets another test runs (and checks more closely than running it): the text before each."""


def snippets() -> list[tuple[str, int, str, str]]:
    """(section or subsection, index in it, the code to run: its earlier snippets and this one, the text just before it) for every ```python block."""
    found, section, earlier = [], "", []
    for part in re.split(r"^(##+ .*)$", README, flags=re.M):
        if part.startswith("##"):
            section, earlier = part.lstrip("#").strip(), []
            continue
        for match in re.finditer(r"```python\n(.*?)```", part, re.S):
            before = part[max(0, match.start() - 400):match.start()]
            found.append((section, len(earlier), "\n".join([*earlier, match.group(1)]), before))
            earlier.append(match.group(1))
    return found


SNIPPETS = snippets()


def test_the_readme_has_its_snippets():
    sections = {section for section, *_ in SNIPPETS}
    assert {"In Python", "Write your own task", "Many aircraft at once: the native vector env",
            "Seeing a flight: Rerun recordings and videos", 'A live window: `render_mode="human"`'} <= sections, sections
    for marker, where in RUN_ELSEWHERE.items():
        assert any(marker in before for *_, before in SNIPPETS), f"no snippet after {marker!r} any more"
        path, test = where.split(" ")[0].split("::")
        assert f"def {test}(" in (ROOT / path).read_text(), where


@pytest.mark.parametrize("section, index, code, before", SNIPPETS, ids=[f"{s[0]}-{s[1]}" for s in SNIPPETS])
def test_readme_snippet_runs(section, index, code, before, tmp_path, request):
    for marker, where in RUN_ELSEWHERE.items():
        if marker in before:
            pytest.skip(f"run by {where}")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["OMP_NUM_THREADS"] = "1"  # torch's thread pool spins on the suite's shared cores (a 2 s PPO update took 40 s)
    if 'render_mode="human"' in code:  # a window: on a virtual display, with GLFW
        env = {k: v for k, v in env.items() if k != "MUJOCO_GL"} | {"DISPLAY": request.getfixturevalue("display")}
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, f"{section} #{index}:\n{code}\n{result.stderr[-3000:]}"
