"""The API reference (MkDocs + mkdocstrings, ``make docs``): it builds with no warning, every public
module is on a page, and every public class, function and method has a docstring."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import tailsitter

ROOT = Path(__file__).resolve().parents[1]
PAGES = ROOT / "docs" / "api"
NOT_LIBRARY = ("tailsitter.scripts", "tailsitter.assets", "tailsitter.setup", "tailsitter.envs.physics._aero")
"""Command-line programs (their --help is their documentation), data, the build script and the
compiled plugin."""

KNOWN_UNDOCUMENTED = {
    # in files of other branches (issue 18: envs/physics; the lead: envs/tasks; issue 21:
    # controllers/agent_format), to be documented there; this test fails once they are
    ("tailsitter.controllers.agent_format", "ObservationNormalizer.normalize_obs"),
    ("tailsitter.envs.physics.aero", "CoefficientModel.coefficients"),
    ("tailsitter.envs.physics.aero", "CoefficientModel.coefficients_array"),
    ("tailsitter.envs.tasks.roll_manifold", "RollDynamicsManifold.V"),
    ("tailsitter.envs.tasks.roll_manifold", "RollDynamicsManifold.M"),
}


def library_modules() -> list[str]:
    names = ["tailsitter"] + [m.name for m in pkgutil.walk_packages(tailsitter.__path__, "tailsitter.")]
    return [n for n in names if not n.startswith(NOT_LIBRARY) and not n.split(".")[-1].startswith("_")]


def undocumented(module_name: str) -> list[str]:
    """Public classes, functions and methods defined in the module without a docstring (a method
    inheriting one from a base class counts as documented)."""
    module = importlib.import_module(module_name)
    missing = [] if (module.__doc__ or "").strip() else ["<module>"]
    for name, obj in vars(module).items():
        if name.startswith("_") or not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        if getattr(obj, "__module__", None) != module_name:
            continue
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                member = member.__func__ if isinstance(member, (staticmethod, classmethod)) else member
                member = member.fget if isinstance(member, property) else member
                if not inspect.isfunction(member) or (member.__doc__ or "").strip():
                    continue
                if any((getattr(getattr(base, attr, None), "__doc__", None) or "").strip() for base in obj.__mro__[1:]):
                    continue
                missing.append(f"{name}.{attr}")
    return missing


def test_every_public_name_has_a_docstring():
    missing = {(m, name) for m in library_modules() for name in undocumented(m)}
    assert missing <= KNOWN_UNDOCUMENTED, sorted(missing - KNOWN_UNDOCUMENTED)
    assert KNOWN_UNDOCUMENTED <= missing, f"documented now, drop from KNOWN_UNDOCUMENTED: {KNOWN_UNDOCUMENTED - missing}"


def test_every_public_module_is_on_a_page():
    on_pages = {m for page in PAGES.glob("*.md") for m in re.findall(r"^::: (\S+)", page.read_text(), re.M)}
    assert set(library_modules()) <= on_pages, sorted(set(library_modules()) - on_pages)
    assert on_pages <= set(library_modules()), sorted(on_pages - set(library_modules()))


def test_the_reference_builds_with_no_warning(tmp_path):
    mkdocs = shutil.which("mkdocs", path=str(Path(sys.executable).parent))
    if mkdocs is None:
        pytest.skip("mkdocs is not installed (the docs extra: pip install 'tailsitter[docs]')")
    run = subprocess.run([mkdocs, "build", "--strict", "-f", str(ROOT / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "WARNING" not in run.stderr + run.stdout, run.stderr[-3000:]
    page = (tmp_path / "site" / "sb3" / "index.html").read_text()
    assert "make_vec_env" in page and "n_envs" in page, "the docstrings are on the pages"
