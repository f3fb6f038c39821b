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
    assert lines[0] == ("| task | policy | airframe | success (95 % CI) | tracking RMS | settling time | altitude lost "
                        "| mass sweep: lowest success |")
    assert len(lines) == 4  # header, rule, casau, random
    assert lines[2] == "| recovery | casau | casau | 90% [70%, 100%] of 20 | 0.25 m/s (speed) | – | – | 40% (mass ×1.2) |"
    # an undefined metric is shown missing; of equal rates the lowest sweep value is named
    assert lines[3] == "| recovery | random | casau | 0% [0%, 10%] of 20 | – | – | – | 0% (mass ×0.8) |"


def test_the_runs_of_a_config_are_one_row_with_their_bootstrap_interval(tmp_path):
    rows = [{**_row(f"hover_ppo@{k}", "nominal", 1.0, s), "family": "hover_ppo"} for k, s in ((1, 0.8), (2, 0.9))]
    rows += [{**_row("casau", "nominal", 1.0, 0.85), "family": ""}]
    with (tmp_path / "summary.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS + ("family",))
        writer.writeheader()
        writer.writerows(rows)
    seed_fields = ("task", "family", "sweep", "value", "runs", "training_seeds", "episodes_per_run", "seeds", "success",
                   "success_lo", "success_hi", "success_runs", "tracking_rms_iqm", "settling_time_iqm",
                   "altitude_lost_iqm")
    with (tmp_path / "seeds.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=seed_fields)
        writer.writeheader()
        writer.writerow(dict(task="recovery", family="hover_ppo", sweep="nominal", value=0.0, runs=2, training_seeds="1 2",
                             episodes_per_run=20, seeds="0..19", success=0.85, success_lo=0.7, success_hi=0.95,
                             success_runs="0.800 0.900", tracking_rms_iqm=0.2, settling_time_iqm=2.5,
                             altitude_lost_iqm=0.5))
    table = results_table.results_table(results_table.read_summary(tmp_path / "summary.csv"),
                                        results_table.read_summary(tmp_path / "seeds.csv"))
    lines = table.splitlines()
    assert len(lines) == 4  # header, rule, the config's runs as one row, casau
    assert lines[2] == ("| recovery | hover_ppo: 2 training seeds (80% / 90%) | casau | 85% [70%, 95%] of 2 × 20 | "
                        "0.2 m/s IQM | 2.5 s IQM | 0.50 m IQM |")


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
