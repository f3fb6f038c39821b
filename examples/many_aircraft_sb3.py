"""Many aircraft with stable-baselines3: PPO on 64 hovering aircraft stepped as one MuJoCo batch.

    python examples/many_aircraft_sb3.py [--timesteps 100000] [--n-envs 64]

Needs the rl extra (pip install 'tailsitter[rl]'). A real agent takes about 3 M steps
(tailsitter-train --env hover: 6 min on 2 CPUs); this example trains a few updates and
evaluates the result on 10 seeded episodes.
"""

import argparse

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecNormalize

from tailsitter.sb3 import make_vec_env

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--timesteps", type=int, default=100_000)
parser.add_argument("--n-envs", type=int, default=64)
args = parser.parse_args()
torch.set_num_threads(1)     # a small MLP: one thread is faster than several (as tailsitter-train does)

# actions in [-1, 1]^2 (0 = hover thrust, no torque): what a Gaussian policy learns best
venv = make_vec_env("TailSitter/Hover-v0", n_envs=args.n_envs, seed=0, env_kwargs={"action_space": "normalized"})
venv = VecNormalize(venv, norm_reward=False)
model = PPO("MlpPolicy", venv, n_steps=128, batch_size=2048, seed=0, device="cpu")
model.learn(args.timesteps)
print(f"trained {model.num_timesteps} steps on {venv.num_envs} aircraft")

evaluation = make_vec_env("TailSitter/Hover-v0", n_envs=10, seed=10_000, env_kwargs={"action_space": "normalized"})
evaluation = VecNormalize(evaluation, training=False, norm_reward=False)
evaluation.obs_rms = venv.obs_rms            # the training's observation statistics, frozen
mean, std = evaluate_policy(model, evaluation, n_eval_episodes=10)
print(f"evaluation on 10 fresh seeds: return {mean:.1f} ± {std:.1f} (a perfect hover scores about 500)")
