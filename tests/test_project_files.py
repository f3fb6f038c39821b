"""The files a project of this kind has (CHANGELOG.md, CITATION.cff, CONTRIBUTING.md, py.typed) exist
and agree with the package: one version, the README's references cited, the commands they name exist."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

import tailsitter

ROOT = Path(__file__).resolve().parents[1]


def project_field(name: str) -> str:
    """A string field of pyproject.toml's [project] table (no tomllib before Python 3.11)."""
    match = re.search(rf'^{name} = (?:\{{ text = )?"([^"]+)"', (ROOT / "pyproject.toml").read_text(), re.M)
    assert match, name
    return match.group(1)


def test_one_version_everywhere():
    pyproject = project_field("version")
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert tailsitter.__version__ == pyproject == citation["version"]
    assert f"## {pyproject} " in (ROOT / "CHANGELOG.md").read_text()


def test_citation_is_valid_cff_and_cites_the_readme_references():
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert citation["cff-version"] == "1.2.0"
    for key in ("message", "title", "authors", "license", "type"):
        assert citation[key], key
    assert citation["license"] == project_field("license")
    readme = (ROOT / "README.md").read_text()
    references = " ".join(readme[readme.index("## References"):].split())
    for ref in citation["references"]:
        first_author = ref["authors"][0]["family-names"]
        assert ref["title"] in references, ref["title"]
        assert first_author in references, first_author
        if "doi" in ref:
            assert f"doi:{ref['doi']}" in references


def test_contributing_names_make_targets_that_exist():
    makefile = (ROOT / "Makefile").read_text()
    targets = set(re.findall(r"^([a-z-]+):", makefile, re.M))
    named = set(re.findall(r"`make ([a-z-]+)", (ROOT / "CONTRIBUTING.md").read_text()))
    assert named and named <= targets, named - targets


def test_the_package_is_typed():
    assert (Path(tailsitter.__file__).parent / "py.typed").exists()
