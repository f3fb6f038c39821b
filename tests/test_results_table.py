"""scripts/results_table.py: the README's results table from a benchmark's summary.csv."""

from __future__ import annotations

import csv

import pytest

from tailsitter.scripts import results_table

FIELDS = ("task", "policy", "airframe", "units", "sweep", "value", "episodes", "success", "success_lo",
          "success_hi", "tracking_rms")


def _write(path, rows):
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)


def _row(policy, sweep, value, success, rms="0.25"):
    return dict(task="recovery", policy=policy, airframe="casau", units="SI", sweep=sweep, value=value, episodes=20,
                success=success, success_lo=max(0.0, float(success) - 0.2), success_hi=min(1.0, float(success) + 0.1),
                tracking_rms=rms)


def test_one_row_per_nominal_policy_with_the_worst_sweep_point(tmp_path, capsys):
    rows = [_row("casau", "nominal", 1.0, 0.9), _row("casau", "mass", 0.8, 0.7), _row("casau", "mass", 1.2, 0.4),
            _row("casau", "mass", 1.0, 0.9), _row("random", "nominal", 1.0, 0.0, rms=""),
            _row("random", "mass", 0.8, 0.0), _row("random", "mass", 1.2, 0.0)]
    _write(tmp_path / "summary.csv", rows)
    assert results_table.main([str(tmp_path), "--out", str(tmp_path / "table.md")]) == 0
    table = (tmp_path / "table.md").read_text()
    assert table == capsys.readouterr().out
    lines = table.splitlines()
    assert lines[0] == "| task | policy | airframe | success (95 % CI) | tracking RMS | mass sweep: lowest success |"
    assert len(lines) == 4  # header, rule, casau, random
    assert lines[2] == "| recovery | casau | casau | 90% [70%, 100%] of 20 | 0.25 m/s (speed) | 40% (mass ×1.2) |"
    # an undefined metric is shown missing; of equal rates the lowest sweep value is named
    assert lines[3] == "| recovery | random | casau | 0% [0%, 10%] of 20 | – | 0% (mass ×0.8) |"


def test_a_shipped_agent_is_labelled_with_its_budget_and_wall_time():
    pytest.importorskip("stable_baselines3")
    from tailsitter.controllers.sb3_policy import shipped_agents

    name = sorted(shipped_agents())[0]
    label = results_table.agent_label(name)
    assert label.startswith(f"{name} (") and " M steps, " in label and label.endswith(" min)")
    assert results_table.agent_label("casau") == "casau"


@pytest.mark.parametrize("content, message", [(None, "no such file"), ("a,b\n1,2\n", "not a benchmark summary")])
def test_a_missing_or_foreign_file_is_an_argparse_error(tmp_path, capsys, content, message):
    path = tmp_path / "summary.csv"
    if content is not None:
        path.write_text(content)
    with pytest.raises(SystemExit) as info:
        results_table.main([str(path)])
    assert info.value.code == 2 and message in capsys.readouterr().err
