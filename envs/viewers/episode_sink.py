"""The Gymnasium wrapper both viewers use: every reset and step handed to a sink (the Rerun
logger, the video writer), or, with no sink, a pass-through that costs nothing per step."""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym


class EpisodeSink(Protocol):
    """What a viewer does with a flight: told of every reset and step, closed once."""

    def on_reset(self, seed: int | None = None) -> None:
        """A reset happened (the env is at the new episode's start)."""

    def on_step(self, reward: float, terminated: bool, truncated: bool, info: dict) -> None:
        """A step happened (what ``env.step`` returned, but the observation)."""

    def close(self) -> None:
        """The recording is complete."""


class EpisodeSinkWrapper(gym.Wrapper):
    """``env`` with every ``reset`` (its seed) and ``step`` (reward, flags, info) handed to
    ``sink`` after the env has run it; ``sink=None``: the inner env's methods bound directly
    (no extra Python frame per step). ``close()`` closes the sink, then the env."""

    def __init__(self, env: gym.Env, sink: EpisodeSink | None):
        super().__init__(env)
        self.sink = sink
        self.enabled = sink is not None
        if sink is None:
            self.step = env.step  # type: ignore[method-assign]
            self.reset = env.reset  # type: ignore[method-assign]

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.sink.on_reset(seed)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.sink.on_step(reward, terminated, truncated, info)
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        if self.sink is not None:
            self.sink.close()
        super().close()
