"""A task of your own, written once for one aircraft and for many (the README's
"Write your own task"): climb 5 m and hold it, registered as MyLab/Climb-v0.

    python examples/custom_task.py
"""

import math
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

import tailsitter  # noqa: F401
from tailsitter.envs.tasks import ReferenceGeometry, RewardWeights, Task, Tracking, register_task


@dataclass(frozen=True)
class ClimbConfig:
    altitude: float = 10.0        # start [m]
    climb: float = 5.0            # [m] above the start
    duration: float = 4.0         # [s]
    reset_noise: dict = field(default_factory=lambda: {"z": 0.5, "vz": 0.3})
    weights: RewardWeights = RewardWeights(position=0.2)


class ClimbTask(Task):
    name = "climb"
    env_id = "MyLab/Climb-v0"
    config_class = ClimbConfig
    default_airframe = "casau"
    observation_names = ("z_error",)
    tracking = Tracking("altitude error", "length")

    def default_state(self):
        return {"x": 0.0, "z": self.config.altitude, "theta": math.pi / 2, "vx": 0.0, "vz": 0.0, "q": 0.0}

    def start_episode(self, xp, s):
        return {"z_ref": s.z + self.config.climb}

    def observation(self, xp, t, s, ep):
        return (s.z - ep["z_ref"],)

    def tracking_error(self, xp, t, s, ep):
        return xp.abs(s.z - ep["z_ref"])

    def reward_terms(self, xp, t, s, ep, effort):
        w = self.config.weights
        return {"alive": w.alive, "altitude": -w.position * self.tracking_error(xp, t, s, ep),
                "effort": -w.effort * effort}

    def is_success(self, xp, t, s, ep):
        return (self.tracking_error(xp, t, s, ep) < 0.5) & (xp.abs(s.vz) < 0.5)

    def reference_geometry(self, start, ep, control_dt):
        return ReferenceGeometry(points=(("target", (start.x, ep["z_ref"])),))


register_task(ClimbTask, replace=True)

env = gym.make("MyLab/Climb-v0", climb=3.0)                       # one aircraft
obs, info = env.reset(seed=0)
weight = env.unwrapped.airframe.weight
for _ in range(50):                                               # 1 s at 1.2 x the weight
    obs, reward, terminated, truncated, info = env.step(np.array([1.2 * weight, 0.0]))
print(f"one aircraft: z_error {obs[-1]:+.2f} m after 1 s, reward terms {sorted(info['reward_terms'])}")

envs = gym.make_vec("MyLab/Climb-v0", num_envs=64, vectorization_mode="vector_entry_point")   # 64 at once
obs, info = envs.reset(seed=0)
for _ in range(50):
    obs, rewards, terminated, truncated, info = envs.step(np.tile([1.2 * weight, 0.0], (64, 1)))
print(f"64 aircraft: mean z_error {obs[:, -1].mean():+.2f} m after 1 s (sub-env 0: {obs[0, -1]:+.2f} m)")
