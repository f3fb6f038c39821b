"""One aircraft: Casau's hover controller holds the hover point of TailSitter/Hover-v0.

    python examples/one_env.py [--seed 0] [--duration 10]
"""

import argparse

import gymnasium as gym
import numpy as np

import tailsitter  # noqa: F401  (registers the TailSitter/* ids)
from tailsitter.controllers.registry import make_policy

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--seed", type=int, default=0)
parser.add_argument("--duration", type=float, default=10.0, help="episode length [s]")
args = parser.parse_args()

env = gym.make("TailSitter/Hover-v0", duration=args.duration)
policy = make_policy("casau", env)            # any baseline by name, or a shipped agent: "hover_ppo"
obs, info = env.reset(seed=args.seed)
policy.reset()
errors, done, steps = [], False, 0
while not done:
    action, _ = policy.predict(obs)           # [thrust N, pitch torque N·m]
    obs, reward, terminated, truncated, info = env.step(action)
    errors.append(info["tracking_error"])     # distance to the hover point [m]
    steps += 1
    done = terminated or truncated
state = env.unwrapped.state
print(f"{steps} steps ({info['time']:.2f} s): success {info['is_success']}, "
      f"RMS position error {np.sqrt(np.mean(np.square(errors))):.3f} m, final x = {state['x']:.3f} m, "
      f"z = {state['z']:.3f} m, pitch = {np.degrees(state['theta']):.1f} deg")
