"""An hvacil controller and a random agent in the gymnasium environment of the paper's house.

Run: python examples/gym_agents.py   (needs the 'gym' extra: pip install 'hvacil[gym]')

Both face the same ten real days (episodes seeded 0..9); an episode's return is
minus hvacil's objective of that day [cents], so closer to zero is better.
"""

import gymnasium as gym
import numpy as np

import hvacil.envs  # noqa: F401  (registers the hvacil/* environments)
from hvacil.control.rules import GreedyController

env = gym.make("hvacil/paper-v0")
house = env.unwrapped
greedy = GreedyController(house.params)
random_returns, greedy_returns = [], []
env.action_space.seed(0)
for episode in range(10):
    observation, info = env.reset(seed=episode)
    total, done = 0.0, False
    while not done:
        observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total += reward
        done = terminated or truncated
    random_returns.append(total)
    greedy_returns.append(house.run_controller(greedy, seed=episode)[0])

print("| agent | mean return over 10 days [cents] |\n|---|---:|")
print(f"| random | {np.mean(random_returns):.1f} |")
print(f"| greedy one-step (hvacil) | {np.mean(greedy_returns):.1f} |")
