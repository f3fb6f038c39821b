"""End-to-end tests of scripts/reproduce_pucci.py and scripts/plot_aerodynamics.py (reads no files outside the project)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tailsitter.envs.physics.aero import NACA0021_RE5E6, NACA0021_RE160K
from tailsitter.scripts import plot_aerodynamics, reproduce_pucci


def _write_table(path, model, noise=0.0):
    alpha_deg = np.arange(0, 181, 5.0)
    cl, cd = model.coefficients_array(np.radians(alpha_deg))
    cl = cl + noise
    with open(path, "w") as f:
        f.write("alpha_deg,cl,cd\n")
        f.writelines(f"{a:g},{float(lift)!r},{float(drag)!r}\n" for a, lift, drag in zip(alpha_deg, cl, cd))


def test_plot_aerodynamics_rms_and_pngs(tmp_path, capsys):
    _write_table(tmp_path / "naca0021_re160k.csv", NACA0021_RE160K, noise=0.01)
    _write_table(tmp_path / "naca0021_re5e6.csv", NACA0021_RE5E6)
    errors = plot_aerodynamics.rms_errors(tmp_path)
    # a table made from (22) itself: the blend's RMS is the injected offset (0.01) or zero
    assert errors[("Re = 160e3", "(22) blend")]["cl_all"] == pytest.approx(0.01, abs=1e-12)
    assert errors[("Re = 5e6", "(22) blend")]["cl_all"] < 1e-12
    assert errors[("Re = 5e6", "(22) blend")]["cd_all"] < 1e-12
    assert errors[("Re = 5e6", "(19) small α")]["cl_all"] > 1.0  # (19) is far off near 90°
    out = tmp_path / "png"
    assert plot_aerodynamics.main(["--out", str(out), "--data-dir", str(tmp_path)]) == 0
    assert (out / "aero_full.png").stat().st_size > 10_000
    assert (out / "aero_small_alpha.png").stat().st_size > 10_000
    assert "(22) blend" in capsys.readouterr().out


def test_plot_aerodynamics_missing_data(tmp_path):
    with pytest.raises(SystemExit):
        plot_aerodynamics.main(["--out", str(tmp_path), "--data-dir", str(tmp_path / "nowhere")])


def test_reproduce_pucci_main(tmp_path, capsys):
    assert reproduce_pucci.main(["--out", str(tmp_path)]) == 0
    assert (tmp_path / "pucci_fig5.png").stat().st_size > 20_000
    text = capsys.readouterr().out
    assert "θ_end (Pucci) [deg]" in text and "success=True" in text
    line = next(ln for ln in text.splitlines() if ln.startswith("α_end"))
    paper, ours = map(float, line.split()[-2:])
    assert paper == 4.0 and ours == pytest.approx(4.0, abs=0.3)


def test_reproduce_pucci_rejects_bad_arguments(tmp_path):
    with pytest.raises(SystemExit):
        reproduce_pucci.main(["--out", str(tmp_path), "--control-dt", "0"])
    assert math.isfinite(reproduce_pucci.PAPER["theta_end_deg"])
