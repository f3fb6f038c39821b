"""The shipped Sheldahl–Klimas NACA 00xx tables (package data) and Pucci's NACA 0021 model (22) fit at Re 160e3."""

from __future__ import annotations

import csv
import importlib.resources
import math
from pathlib import Path

import numpy as np
import pytest
import tomllib

from tailsitter.envs.physics.aero import NACA0021_RE160K
from tailsitter.scripts import plot_aerodynamics

TABLES = Path(str(importlib.resources.files("tailsitter.assets") / "airfoils"))


def _table(name: str) -> np.ndarray:
    """Rows (alpha [deg], c_L, c_D) of a shipped CSV, read here without the project's reader."""
    with (TABLES / name).open(newline="") as f:
        return np.array([[float(r["alpha_deg"]), float(r["cl"]), float(r["cd"])] for r in csv.DictReader(f)])


def test_the_tables_are_package_data_with_their_source_cited():
    names = sorted(p.name for p in TABLES.glob("*.csv"))
    assert "naca0021_re160k.csv" in names and "naca0021_re5e6.csv" in names and len(names) == 9
    sources = (TABLES / "SOURCES.md").read_text()
    assert "SAND80-2114" in sources and "Sheldahl" in sources and "Klimas" in sources
    assert "SAND80-2114" in (TABLES / "README.md").read_text()
    root = Path(__file__).parents[1]
    data = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert {"airfoils/*.csv", "airfoils/*.md"} <= set(data["tailsitter.assets"])  # installed with the wheel
    a = _table("naca0021_re160k.csv")
    assert a.shape == (51, 3) and a[0, 0] == 0.0 and a[-1, 0] == 180.0 and np.all(np.diff(a[:, 0]) > 0)
    assert plot_aerodynamics.DEFAULT_DATA_DIR == TABLES  # the script reads the package's copy by default
    with pytest.raises(ValueError, match="naca0021_re160k.csv"):
        plot_aerodynamics.airfoil_table("naca0012.csv")  # says which tables exist


def test_pucci_naca0021_model_fits_the_re160k_table_as_measured():
    """RMS of c_L and c_D of NACA0021_RE160K (Pucci (22), parameters (23)) against Sheldahl & Klimas
    at Re = 160e3: over the whole table (0..180 deg) and over alpha <= 20 deg."""
    a = _table("naca0021_re160k.csv")
    cl, cd = NACA0021_RE160K.coefficients_array(np.radians(a[:, 0]))
    small = a[:, 0] <= 20.0

    def rms(x):
        return float(np.sqrt(np.mean(np.square(x))))

    measured = {"cl_all": rms(cl - a[:, 1]), "cd_all": rms(cd - a[:, 2]),
                "cl_small": rms(cl[small] - a[small, 1]), "cd_small": rms(cd[small] - a[small, 2])}
    assert measured == pytest.approx({"cl_all": 0.124939, "cd_all": 0.067379, "cl_small": 0.015159,
                                      "cd_small": 0.025215}, abs=5e-7)
    assert plot_aerodynamics.rms_errors()[("Re = 160e3", "(22) blend")] == pytest.approx(measured, rel=1e-12)
    # the blend is the better of the three models over the whole range, for both coefficients
    errors = plot_aerodynamics.rms_errors()
    for key in ("cl_all", "cd_all"):
        assert errors[("Re = 160e3", "(22) blend")][key] == min(e[key] for (case, _), e in errors.items()
                                                                 if case == "Re = 160e3")
    assert math.isclose(cl[0], 0.0, abs_tol=1e-12)  # symmetric section: no lift at alpha = 0


def test_plot_aerodynamics_works_from_any_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # no project folder around: the tables come from the package
    assert plot_aerodynamics.main(["--out", "aero"]) == 0
    out = capsys.readouterr().out
    assert "Re = 160e3   (22) blend        0.1249    0.0674        0.0152        0.0252" in out
    for name in ("aero_full.png", "aero_small_alpha.png"):
        assert (tmp_path / "aero" / name).stat().st_size > 10_000
