"""Train a stable-baselines3 agent on an hvacil gym environment, save it, and score it on the test days in the env.

Run: python examples/train_rl_agent.py [STEPS] [OUT.zip]   (needs the 'rl' extra: pip install 'hvacil[rl]')

The recipe of hvacil.rl (and of ``hvacil compare --drl``): the environment's own scaling
(normalize=True), the inputs of the richest imitation variant, one-day episodes on the
training days that start where the last one ended (carry_state), rewards scaled by
VecNormalize, PPO's defaults, one torch thread. Then ``hvacil evaluate`` runs the saved
agent with the plug-in ``sb3``::

    hvacil evaluate --scenario "heavy-0.95 + time-of-use" --controllers greedy,sb3 \\
        --controller-option model=ppo-heavy-tou.zip

and reports the objective this script prints.
"""

import sys

import gymnasium as gym
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import hvacil.envs  # noqa: F401  (registers the hvacil/* environments)

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 200_000
out = sys.argv[2] if len(sys.argv) > 2 else "ppo-heavy-tou.zip"
torch.set_num_threads(1)

# The 306 training days (the default split), scaled spaces, the physics+prices inputs.
env = gym.make("hvacil/heavy-095-time-of-use-v0", normalize=True, features="physics+prices", carry_state=True)
agent = PPO("MlpPolicy", VecNormalize(DummyVecEnv([lambda: env]), norm_obs=False, norm_reward=True), seed=0,
            device="cpu")
agent.learn(total_timesteps=steps)
agent.save(out)

# The 90 test days as one episode from a cold start, as hvacil evaluate runs them: the return is minus the objective.
test = gym.make("hvacil/heavy-095-time-of-use-v0", normalize=True, features="physics+prices", split="test",
                episode_days=90)
observation, _ = test.reset(seed=0, options={"day": 0})
total, done = 0.0, False
while not done:
    action, _ = agent.predict(observation, deterministic=True)
    observation, reward, terminated, truncated, _ = test.step(action)
    total += reward
    done = terminated or truncated
print(f"saved {out} after {agent.num_timesteps} steps; objective on the 90 test days in the env: {-total:.2f} cents")
