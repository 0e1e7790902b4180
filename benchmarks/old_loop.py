"""The one-at-a-time closed loop of hvacil 0.1, for the side-by-side figure in the README.

Run it against a checkout of commit 4b724d5 (hvacil 0.1), pinned to one core::

    git worktree add /tmp/hvacil-0.1 4b724d5
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 PYTHONPATH=/tmp/hvacil-0.1/src \\
        taskset -c 0 python benchmarks/old_loop.py

It uses 0.1's module names, so it does not run against this version.
"""

import time

import numpy as np
from hvacil import PAPER, load_default_test_days, load_default_train_days
from hvacil.controllers import ImitationController
from hvacil.dataset import label_days
from hvacil.policy import MLPPolicy, TrainingSettings
from hvacil.simulation import simulate_controller

data = label_days(load_default_train_days()[:30], PAPER, progress=False)
policy = MLPPolicy(settings=TrainingSettings(max_epochs=2)).fit(data.features(), data.labels, groups=data.groups,
                                                                params=PAPER)
days = load_default_test_days()
controller = ImitationController(policy)
times = []
for _ in range(5):
    start = time.perf_counter()
    simulate_controller(controller, days, PAPER)
    times.append(time.perf_counter() - start)
print(f"hvacil 0.1 closed loop, imitation, {len(days)} days: {np.median(times) * 1e3:.1f} ms (median of 5)")
