"""tailsitter-train --timesteps N trains what it says, or says what it rounds to (whole updates)."""

from __future__ import annotations

import pytest

pytest.importorskip("stable_baselines3")

from tailsitter.scripts.train import timesteps_trained  # noqa: E402


def test_whole_ppo_updates_and_the_notice():
    assert timesteps_trained(8192, 64, 128, "ppo") == (8192, None)  # a whole number of updates: as asked
    total, notice = timesteps_trained(20000, 64, 128, "ppo")
    assert total == 24576 and total % (64 * 128) == 0 and total - 20000 < 64 * 128
    assert notice == "--timesteps 20000 trains 24576 steps: 3 whole PPO updates of 8192 steps (128 steps x 64 envs)"
    total, notice = timesteps_trained(1001, 4, None, "sac")  # off-policy: whole steps of every env
    assert total == 1004 and "251 whole steps of all 4 envs" in notice
    assert timesteps_trained(1, 1, None, "td3") == (1, None)
