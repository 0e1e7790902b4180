"""gymnasium environments: the checker passes, returns are minus hvacil's objective, seeding is gymnasium's."""

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from hvacil.control.rules import GreedyController, HysteresisThermostat  # noqa: E402
from hvacil.data import load_default_test_days  # noqa: E402
from hvacil.envs import ENV_IDS, HvacilEnv, env_id  # noqa: E402
from hvacil.errors import ConfigError  # noqa: E402
from hvacil.evaluation.simulation import simulate_controller  # noqa: E402
from hvacil.experiments.scenario import packaged_scenarios  # noqa: E402
from hvacil.objective import compute_objective  # noqa: E402


def test_every_packaged_scenario_is_registered():
    assert set(ENV_IDS.values()) == set(packaged_scenarios())
    assert env_id("heavy-0.95 + time-of-use") == "hvacil/heavy-095-time-of-use-v0"  # no dot: a save path keeps it
    with pytest.warns(DeprecationWarning, match=r"hvacil/heavy-0.95-time-of-use-v0 is deprecated: use "
                                                 r"hvacil/heavy-095-time-of-use-v0"):
        old = gym.make("hvacil/heavy-0.95-time-of-use-v0")
    assert old.unwrapped.params == packaged_scenarios()["heavy-0.95 + time-of-use"].params
    assert all("." not in eid for eid in ENV_IDS)
    env = gym.make("hvacil/paper-v0")
    assert env.unwrapped.params == packaged_scenarios()["paper"].params
    env.close()


@pytest.mark.parametrize("scenario, kwargs", [
    ("paper", {}), ("heat-pump-on-off", {}), ("two-node", {"features": "prices"}),
    ("continuous", {"episode_days": 2}), ("paper", {"features": "prices+forecast"}),
    ("two-node", {"features": "physics"}), ("two-node, air temperature only", {"features": "physics"}),
    ("site", {"features": "physics+schedule", "episode_days": 2}),  # sun, people, a schedule, the filter
])
def test_gymnasiums_checker_passes(scenario, kwargs):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*symmetric and normalized Box action space.*")
        warnings.filterwarnings("ignore", message=".*Box observation space m.*infinity.*")
        check_env(HvacilEnv(scenario, **kwargs), skip_render_check=True)


class RandomPower:
    """Powers from -2 kW to Pmax + 3 kW: discomfort both ways, clipping, on/off switching."""

    forecast = None
    name = "random"

    def __init__(self, top):
        self.rng, self.top = np.random.default_rng(3), top

    def reset(self, context):
        pass

    def decide(self, observation):
        return float(self.rng.uniform(-2.0, self.top + 3.0))


@pytest.mark.parametrize("scenario", ["paper", "continuous", "heat-pump", "heat-pump-on-off", "two-node"])
@pytest.mark.parametrize("rule", ["random", "thermostat"])
def test_an_episodes_return_is_minus_the_objective(scenario, rule, test_days):
    """The simulator's requested powers replayed through the environment: return = -objective to 1e-6."""
    params = packaged_scenarios()[scenario].params
    env = HvacilEnv(scenario, episode_days=3)
    days = list(env.days)[10:13]
    controller = RandomPower(env.max_power_kw) if rule == "random" else HysteresisThermostat(params)
    result = simulate_controller(controller, days, params)
    if rule == "random":
        assert result.clipped_steps > 0
    objective = compute_objective(result.power_kw, result.price_cents_per_kwh, result.indoor_temp_c, params,
                                  starts=0.0 if result.starts is None else result.starts).objective_cents
    env.reset(seed=1, options={"day": 10})
    total, steps = 0.0, 0
    for d in range(3):
        for k in range(params.horizon.steps):
            _, reward, terminated, truncated, info = env.step([result.requested_power_kw[d, k]])
            assert info["power_kw"] == pytest.approx(result.power_kw[d, k], abs=1e-12)
            total += reward
            steps += 1
    # A paper-convention day ends the task; continuous operation goes on, so its episode is truncated.
    continuous = params.horizon.mode == "continuous"
    assert (terminated, truncated) == (not continuous, continuous) and steps == 3 * params.horizon.steps
    assert total == pytest.approx(-objective.sum(), abs=1e-6)


def test_an_hvacil_controller_runs_in_the_environment(test_days, params):
    env = HvacilEnv("paper")
    total, rewards = env.run_controller(GreedyController(params), options={"day": 4})
    result = simulate_controller(GreedyController(params), [env.days[4]], params)
    objective = compute_objective(result.power_kw, result.price_cents_per_kwh, result.indoor_temp_c, params)
    assert len(rewards) == 24 and total == pytest.approx(-objective.objective_cents[0], abs=1e-6)


def test_seeding_is_gymnasiums():
    a, b = HvacilEnv("paper", features="prices+forecast"), HvacilEnv("paper", features="prices+forecast")
    obs_a, info_a = a.reset(seed=7)
    obs_b, info_b = b.reset(seed=7)
    np.testing.assert_array_equal(obs_a, obs_b)
    assert info_a["date"] == info_b["date"]
    dates = {a.reset(seed=s)[1]["date"] for s in range(20)}
    assert len(dates) > 5  # seeds pick different days


def test_vector_environment():
    envs = gym.vector.SyncVectorEnv([lambda: HvacilEnv("paper") for _ in range(3)])
    obs, _ = envs.reset(seed=[0, 1, 2])
    assert obs.shape == (3, 4)
    returns = np.zeros(3)
    for _ in range(24):
        obs, reward, terminated, truncated, _ = envs.step(np.full((3, 1), 5.0))
        returns += reward
    assert terminated.all() and (returns < 0).all()
    envs.close()


def test_the_splits_are_the_packaged_ones_and_training_is_the_default():
    from hvacil.data import load_default_train_days, load_default_validation_days

    assert [d.date for d in HvacilEnv("paper").days] == load_default_train_days().dates
    assert [d.date for d in HvacilEnv("paper", split="validation").days] == load_default_validation_days().dates
    assert [d.date for d in HvacilEnv("paper", split="test").days] == load_default_test_days().dates
    tou = HvacilEnv(packaged_scenarios()["time-of-use"].params, split="test")  # bare parameters: their tariff too
    assert tou.days[1].price_cents_per_kwh.max() > load_default_test_days()[1].price_cents_per_kwh.max()


def test_bad_options_are_refused():
    with pytest.raises(ConfigError, match=r"unknown scenario 'nope'; allowed: paper"):
        HvacilEnv("nope")
    env = HvacilEnv("paper")  # the 306 training days by default
    with pytest.raises(ConfigError, match=r"options\['day'\]=999; allowed: an integer 0..305"):
        env.reset(options={"day": 999})
    with pytest.raises(ConfigError, match=r"options\['day'\]=90; allowed: an integer 0..89"):
        HvacilEnv("paper", split="test").reset(options={"day": 90})
    with pytest.raises(ConfigError, match=r"split='holdout' is not allowed; allowed: train, validation, test"):
        HvacilEnv("paper", split="holdout")
    with pytest.raises(ConfigError, match=r"give days or split='test', not both"):
        HvacilEnv("paper", days=load_default_test_days(), split="test")
    with pytest.raises(ConfigError, match=r"features='on-off' needs an on/off heat pump"):
        HvacilEnv("paper", features="on-off")
    with pytest.raises(ConfigError, match=r"episode_days=0; allowed: an integer >= 1"):
        HvacilEnv("paper", episode_days=0)


def test_the_env_refuses_what_gymnasium_refuses_with_its_own_error_types():
    env = HvacilEnv("paper")
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before step\(\)"):
        env.step([1.0])
    for options, message in (({"initial_temp_c": float("nan")}, r"options\['initial_temp_c'\]=nan; allowed: a number "
                               r"from -60 to 80 \[°C\]"),
                             ({"initial_temp_c": float("inf")}, r"=inf; allowed"),
                             ({"initial_temp_c": -1000}, r"=-1000; allowed"),
                             ({"initial_temp_c": True}, r"=True; allowed"),
                             ({"intial_temp_c": 18.0}, r"reset options 'intial_temp_c' are not known; allowed: day, "
                              r"initial_temp_c")):
        with pytest.raises(gym.error.Error, match=message):
            env.reset(seed=0, options=options)
    env.reset(seed=0, options={"day": 0, "initial_temp_c": 18.0})
    for action in ("5", [1.0, 2.0], [], [[1.0]], True, [float("nan")], np.array(["5"])):
        with pytest.raises(gym.error.InvalidAction, match=r"action .*(allowed: one power|not a finite power)"):
            env.step(action)
    assert isinstance(ConfigError("x"), Exception)  # the same errors are hvacil's ConfigError too
    for _ in range(24):
        _, reward, terminated, truncated, _ = env.step(np.array([2.0]))
        assert np.isfinite(reward)
    assert terminated and not truncated
    with pytest.raises(gym.error.ResetNeeded, match="the episode has ended: call reset"):
        env.step([1.0])
    with pytest.raises(ConfigError):
        env.step([1.0])
    env.reset(seed=1)
    env.step(3.0)  # a scalar is one power too


def test_an_air_temperature_only_env_observes_the_estimate_and_rewards_the_truth():
    from hvacil.envs import HvacilEnv, env_id
    from hvacil.objective import compute_discomfort_k

    env = HvacilEnv("two-node, air temperature only", features="physics")
    assert env_id("two-node, air temperature only") == "hvacil/two-node-air-temperature-only-v0"
    observation, info = env.reset(seed=3, options={"day": 5})
    model = env.params.model
    assert observation[1] == pytest.approx(model.indoor_one(info["estimated_state"]))
    for _ in range(20):
        observation, reward, _, _, info = env.step([4.0])
    truth, seen = info["state"], info["estimated_state"]
    assert not np.allclose(truth, seen) and np.abs(truth - seen).max() < 0.3
    assert observation[1] == pytest.approx(model.indoor_one(seen))
    assert abs(info["measured_temp_c"] - model.indoor_one(truth)) < 1.0
    band = env.params.comfort
    expected = -(info["cost_cents"] + env.params.alpha_cents_per_kh * float(
        compute_discomfort_k(model.indoor_one(truth), band.lower_c, band.upper_c)) * env.params.horizon.step_h)
    assert reward == pytest.approx(expected)


def test_a_continuous_episode_can_start_warm_from_the_greedy_rules_preceding_days(test_days):
    from hvacil.control.rules import GreedyController

    params = packaged_scenarios()["two-node"].params
    env = HvacilEnv("two-node", split="test", warm_up_days=3)
    observation, _ = env.reset(seed=0, options={"day": 10})
    run = simulate_controller(GreedyController(params), list(env.days)[7:10], params)
    np.testing.assert_allclose(env._state, run.state[-1, -1])
    assert observation[1] == pytest.approx(params.comfort.lower_c, abs=0.05)  # a heated house, not a cold one
    cold, _ = HvacilEnv("two-node", split="test").reset(seed=0, options={"day": 10})
    assert cold[1] == pytest.approx(env.days[10].outdoor_temp_c[0])
    first, _ = env.reset(seed=0, options={"day": 0})  # nothing before the first day: a cold start
    assert first[1] == pytest.approx(env.days[0].outdoor_temp_c[0])
    with pytest.raises(ConfigError, match=r"warm_up_days is for continuous operation"):
        HvacilEnv("paper", warm_up_days=2)
    with pytest.raises(ConfigError, match=r"warm_up_days=-1; allowed: an integer >= 0"):
        HvacilEnv("two-node", warm_up_days=-1)


@pytest.mark.parametrize("scenario, features", [("paper", None), ("two-node", "physics"),
                                                ("heat-pump-on-off", None), ("two-node + comfort schedule",
                                                                            "physics+schedule")])
def test_an_agent_is_judged_in_the_simulator_as_it_was_trained_in_the_env(scenario, features):
    """A deterministic agent replayed in the env and run through PolicyController in hvacil's closed loop: the
    same powers, and the env's return is minus the simulator's objective. (Where the state is estimated from a
    noisy sensor the two draw their noise from different generators, so the powers differ by the noise.)"""
    from hvacil.control.agents import PolicyController

    class Agent:  # an SB3-like model: predict(obs, deterministic) -> (action, state)
        def predict(self, observation, deterministic=True):
            return np.array([max(0.0, 0.8 * (21.0 - observation[1]) + 0.05 * observation[3])]), None

    env = HvacilEnv(scenario, split="test", features=features, episode_days=2)
    params = env.params
    observation, _ = env.reset(seed=0, options={"day": 20})
    total, powers = 0.0, []
    for _ in range(2 * params.horizon.steps):
        action, _ = Agent().predict(observation)
        observation, reward, terminated, truncated, info = env.step(action)
        total += reward
        powers.append(info["power_kw"])
    days = list(env.days)[20:22]
    result = simulate_controller(PolicyController(Agent(), params, features), days, params)
    np.testing.assert_allclose(result.power_kw.ravel(), powers, atol=1e-9)
    objective = compute_objective(result.power_kw, result.price_cents_per_kwh, result.indoor_temp_c, params,
                                  dates=result.dates).objective_cents.sum()
    assert total == pytest.approx(-objective, rel=1e-4)  # 0.01 %
    with pytest.raises(ConfigError, match="the agent has no predict"):
        PolicyController(object(), params)


@pytest.mark.parametrize("scenario, kwargs", [("paper", {}), ("heat-pump-on-off", {}),
                                              ("heavy-0.95 + time-of-use", {"features": "physics+prices"}),
                                              ("site", {"features": "physics+schedule"})])
def test_normalised_envs_pass_both_checkers_without_a_warning(scenario, kwargs):
    """normalize=True: float32, a [-1, 1] action; gymnasium's checker and stable-baselines3's warn about nothing."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning fails
        check_env(HvacilEnv(scenario, normalize=True, **kwargs), skip_render_check=True)
        sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
        sb3_checker.check_env(HvacilEnv(scenario, normalize=True, **kwargs), warn=True)
    env = HvacilEnv(scenario, normalize=True, **kwargs)
    assert env.action_space.dtype == np.float32 and env.observation_space.dtype == np.float32
    assert (env.action_space.low[0], env.action_space.high[0]) == (-1.0, 1.0)


def test_the_scaling_is_the_documented_one_and_inverts():
    from hvacil.policy.scaling import AgentScaling

    params = packaged_scenarios()["paper"].params
    scaling = AgentScaling("paper", params)
    assert scaling.max_power_kw == pytest.approx(params.model.max_power_kw)
    # outdoor -10 °C, indoor 20 °C, 3 cents/kWh at 18:00 -> (T - 10) / 20, price / 10, (h - 12) / 12
    np.testing.assert_allclose(scaling.observation([-10.0, 20.0, 3.0, 18.0]), [-1.0, 0.5, 0.3, 0.5], rtol=1e-6)
    assert scaling.observation([0.0, 0.0, 0.0, 0.0]).dtype == np.float32
    assert (scaling.power_kw(-1.0), scaling.power_kw(1.0)) == (0.0, pytest.approx(params.model.max_power_kw))
    rng = np.random.default_rng(0)
    for feature_set, name in (("on-off", "heat-pump-on-off"), ("physics+schedule", "site")):
        scaling = AgentScaling(feature_set, packaged_scenarios()[name].params)
        x = rng.normal(10.0, 8.0, len(scaling.names))
        np.testing.assert_allclose(scaling.inputs(scaling.observation(x)), x, rtol=1e-6, atol=1e-5)
        power = rng.uniform(0.0, scaling.max_power_kw)
        assert scaling.power_kw(scaling.action(power)) == pytest.approx(power)
    with_pmax = AgentScaling("on-off", packaged_scenarios()["heat-pump-on-off"].params)
    pmax_column = with_pmax.names.index("max_power_kw")
    assert with_pmax.scale[pmax_column] == with_pmax.max_power_kw  # powers by Pmax


def test_a_normalised_episode_is_the_raw_one_with_scaled_inputs_and_actions():
    raw, scaled = HvacilEnv("two-node", split="test"), HvacilEnv("two-node", split="test", normalize=True)
    x, _ = raw.reset(seed=0, options={"day": 3})
    z, _ = scaled.reset(seed=0, options={"day": 3})
    for k in range(24):
        np.testing.assert_allclose(scaled.scaling.inputs(z), x, rtol=1e-5, atol=1e-4)
        action = np.float32(np.sin(k))  # -1..1
        x, r1, *_ , i1 = raw.step([scaled.scaling.power_kw(action)])
        z, r2, *_ , i2 = scaled.step(np.array([action], dtype=np.float32))
        assert r2 == pytest.approx(r1) and i2["power_kw"] == pytest.approx(i1["power_kw"])


def test_carry_state_starts_an_episode_where_the_last_one_ended():
    env = HvacilEnv("heat-pump-on-off", split="test", carry_state=True)
    env.reset(seed=0, options={"day": 4})
    for _ in range(env.params.horizon.steps - 5):  # cut by hand (as a TimeLimit wrapper would), unit running
        *_, info = env.step([env.max_power_kw])
    end, status = info["state"], env._plant.copy_status()
    _, info = env.reset(options={"day": 40})
    np.testing.assert_allclose(info["state"], end)
    assert (env._plant.on, env._plant.steps_in_state) == (status.on, status.steps_in_state) == (True, 91)
    _, info = env.reset(options={"day": 40, "initial_temp_c": 12.0})  # an explicit start wins
    np.testing.assert_allclose(info["state"], 12.0)
    with pytest.raises(ConfigError, match=r"carry_state is for continuous operation"):
        HvacilEnv("paper", carry_state=True)
    with pytest.raises(ConfigError, match=r"normalize='yes'; allowed: True or False"):
        HvacilEnv("paper", normalize="yes")


def test_a_trained_sb3_agent_scores_the_same_in_evaluate_as_in_its_env(tmp_path):
    """The documented recipe in small: PPO on the normalised env for a few hundred steps, saved and loaded; its
    deterministic return on two test days equals minus hvacil's objective of PolicyController(normalize=True) in
    the closed loop, to 0.01 %."""
    sb3 = pytest.importorskip("stable_baselines3")
    from hvacil.control.agents import PolicyController

    env = HvacilEnv("heavy-0.95 + time-of-use", normalize=True, features="physics+prices", episode_days=1)
    agent = sb3.PPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=2, seed=0, device="cpu")
    agent.learn(total_timesteps=256)
    agent.save(tmp_path / "ppo")
    agent = sb3.PPO.load(tmp_path / "ppo", device="cpu")
    params = env.params
    test = HvacilEnv("heavy-0.95 + time-of-use", split="test", normalize=True, features="physics+prices",
                     episode_days=2)
    observation, _ = test.reset(seed=0, options={"day": 30})
    total = 0.0
    for _ in range(2 * params.horizon.steps):
        action, _ = agent.predict(observation, deterministic=True)
        observation, reward, terminated, truncated, _ = test.step(action)
        total += reward
    assert truncated and not terminated
    controller = PolicyController(agent, params, "physics+prices", normalize=True)
    result = simulate_controller(controller, list(test.days)[30:32], params)
    objective = compute_objective(result.power_kw, result.price_cents_per_kwh, result.indoor_temp_c, params,
                                  dates=result.dates).objective_cents.sum()
    assert total == pytest.approx(-objective, rel=1e-4)
    assert result.power_kw.std() > 0  # it does something other than a constant
