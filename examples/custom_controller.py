"""A controller of your own: a PD hover law behind the Policy interface, flown and recorded like
the baselines.

    python examples/custom_controller.py [--episodes 3]
"""

import argparse
import math

import gymnasium as gym
import numpy as np

import tailsitter  # noqa: F401
from tailsitter.controllers.base import EnvRequirements, Policy
from tailsitter.controllers.rollout import EpisodeOutcome, fly


class PDHover(Policy):
    """Hover: thrust from the altitude error, pitch torque from the pitch error and rate (PD)."""

    requirements = EnvRequirements(tasks=("hover",))

    def __init__(self, env, kz=2.0, dz=1.5, kt=3.0, dt=0.8):
        self.layout = env.unwrapped.observation_layout          # observation entries by name
        self.airframe = env.unwrapped.airframe
        self.gains = kz, dz, kt, dt

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        o = self.layout.decode(observation)
        kz, dz, kt, dt = self.gains
        af = self.airframe
        thrust = af.weight * (1.0 - kz * o["z_error"] - dz * o["vz"]) / max(o["sin_theta"], 0.3)
        torque = -af.inertia_yy * (kt * o["theta_error"] + dt * o["q"]) * 10.0
        low, high = (af.thrust_min, -af.torque_max), (af.thrust_max, af.torque_max)
        return np.clip([thrust, torque], low, high), state


parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--episodes", type=int, default=3)
args = parser.parse_args()

env = gym.make("TailSitter/Hover-v0", wind="calm")
outcome = EpisodeOutcome()
fly(env, PDHover(env), args.episodes, 0, [outcome])           # the rollout loop every tool uses
for k, episode in enumerate(outcome.episodes):
    print(f"episode {k}: {episode['steps']} steps, success {episode['is_success']}, return {episode['return']:.1f}")
assert math.isfinite(sum(e["return"] for e in outcome.episodes))
