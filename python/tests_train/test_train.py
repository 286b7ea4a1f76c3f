"""Real (small) training runs: SB3 PPO and RLlib PPO on cramped_room through coach_kitchen's fast
path, each exported to ONNX and loaded by `coach play`, and a learning check: SB3 PPO self-play
reaches a team score above random play within a fixed budget.

Budgets (the printed figures go to docs/python.md): SB3 and RLlib smoke runs of a few thousand
agent-steps; the learning check `COACH_LEARN_STEPS` agent-steps (default 400,000, ~2.5 min on the
2-core machine without other load). `COACH_TRAIN_LONG=1` runs the longer check (2,000,000 agent-steps).
"""

import json
import os
import pathlib
import re
import shlex
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import need_module

LAYOUT = "cramped_room"
ROOT = pathlib.Path(__file__).resolve().parents[2]


def sb3_act(model):
    return lambda obs: model.predict(obs, deterministic=False)[0]


def test_sb3_ppo_self_play_and_partner_train_export_and_play(tmp_path, coach_play):
    need_module("torch")
    need_module("stable_baselines3")
    import torch
    from stable_baselines3 import PPO

    from coach_kitchen import Bot, Kitchen
    from coach_kitchen.sb3 import KitchenVecEnv, export_onnx

    torch.set_num_threads(1)
    for partner, encoding in [(None, "featurized"), ("greedy", "lossless")]:
        env = KitchenVecEnv(LAYOUT, num_games=4, partner=partner, encoding=encoding, horizon=100,
                            shaped_reward_coef=1.0)
        model = PPO("MlpPolicy", env, n_steps=128, batch_size=256, n_epochs=2, seed=0, device="cpu")
        t0 = time.perf_counter()
        model.learn(total_timesteps=4096)
        dt = time.perf_counter() - t0
        print(f"SB3 PPO {partner or 'self-play'} {encoding}: {model.num_timesteps} agent-steps "
              f"in {dt:.1f} s ({model.num_timesteps / dt:.0f} steps/s)")
        assert model.num_timesteps >= 4096
        assert len(model.ep_info_buffer) > 0, "SB3 saw finished episodes through the VecEnv"
        path = export_onnx(model, tmp_path / f"sb3-{encoding}.onnx", encoding=encoding)
        log = coach_play(path)
        assert '"onnx:' in log
        # The same file as a coach Bot plays the same contract from Python.
        k = Kitchen(LAYOUT)
        assert 0 <= Bot(f"onnx:{path}", k).act(k, 0) < 6


def test_the_docs_sb3_example_trains_exports_and_plays_as_written(tmp_path):
    """docs/python.md's SB3 example, as the docs print it (at most 20 lines) with only its budget cut
    to one rollout, writes a policy that the docs' own `coach play` line plays."""
    need_module("torch")
    need_module("stable_baselines3")
    exe = os.environ.get("COACH_BIN")
    if not (exe and pathlib.Path(exe).is_file()):
        pytest.fail(f"COACH_BIN={exe!r} is not the coach binary")
    docs = (ROOT / "docs/python.md").read_text()
    m = re.search(r"The docs' SB3 example[^\n]*\n```python\n(.*?)```", docs, re.S)
    assert m, "docs/python.md has the SB3 example"
    code = m.group(1)
    lines = [line for line in code.splitlines() if line.strip()]
    assert len(lines) <= 20, f"the example is {len(lines)} lines"
    budget = "total_timesteps=1_000_000"
    assert budget in code, "the example's budget is where this test cuts it"
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", code.replace(budget, "total_timesteps=4096")],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    print(f"docs' SB3 example (one rollout): {time.perf_counter() - t0:.1f} s")
    play = [line for line in lines if line.startswith("# coach play")]
    assert len(play) == 1, "the example ends with the coach play line"
    argv = shlex.split(play[0][2:])
    r = subprocess.run([exe] + argv[1:], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, f"coach play refused the example's policy: {r.stderr}"
    log = (tmp_path / argv[argv.index("--out") + 1]).read_text()
    assert '"onnx:' in log


def test_kitchen_env_policy_exports_with_the_policies_md_recipe(tmp_path, coach_play):
    """The issue's case: SB3 on the gymnasium KitchenEnv, exported exactly as docs/policies.md says
    (`th.zeros(1, 96)`, no reshaping), plays in `coach play`."""
    need_module("torch")
    need_module("stable_baselines3")
    import onnx
    import torch as th
    from stable_baselines3 import PPO

    from coach_kitchen.gym import KitchenEnv

    env = KitchenEnv(LAYOUT, partner="greedy", encoding="featurized", horizon=100)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=256)

    class Logits(th.nn.Module):
        def __init__(self, policy):
            super().__init__()
            self.policy = policy

        def forward(self, obs):
            return self.policy.get_distribution(obs).distribution.logits

    path = str(tmp_path / "ppo.onnx")
    th.onnx.export(Logits(model.policy.eval()), th.zeros(1, 96), path,
                   input_names=["obs"], output_names=["logits"],
                   dynamic_axes={"obs": {0: "N"}, "logits": {0: "N"}}, opset_version=13, dynamo=False)
    m = onnx.load(path)
    m.metadata_props.add(key="coach.encoding", value="featurized")
    onnx.save(m, path)
    assert '"onnx:' in coach_play(path)


def test_rllib_envs_of_one_runner_never_share_a_games_seed():
    """RLlib seeds the ``num_envs_per_env_runner`` envs of a runner s, s + 1, ...: each env's
    games get seeds of their own, so random starts differ across the envs (no game repeated)."""
    need_module("ray")
    from coach_kitchen.rllib import KitchenMultiAgentEnv

    cfg = {"layout": "counter_circuit_o_1order", "num_games": 4, "start": "random_objects"}
    envs = [KitchenMultiAgentEnv(cfg) for _ in range(3)]
    starts = []
    for i, e in enumerate(envs):
        e.reset(seed=7 + i)
        starts += [json.dumps(e.kitchen.state(g), sort_keys=True) for g in range(4)]
    assert len(set(starts)) == 12
    again = KitchenMultiAgentEnv(cfg)
    again.reset(seed=8)
    assert [json.dumps(again.kitchen.state(g), sort_keys=True) for g in range(4)] == starts[4:8]


def test_rllib_ppo_self_play_trains_exports_and_plays(tmp_path, coach_play):
    """RLlib PPO with two envs per env runner (``num_envs_per_env_runner=2``), each of 4 games."""
    need_module("torch")
    ray = need_module("ray")
    from ray.rllib.algorithms.ppo import PPOConfig

    from coach_kitchen.rllib import export_onnx, register

    import torch

    torch.set_num_threads(1)
    name = register()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        config = (
            PPOConfig()
            .environment(name, env_config={"layout": LAYOUT, "num_games": 4, "horizon": 100,
                                           "shaped_reward_coef": 1.0})
            .framework("torch")
            .env_runners(num_env_runners=0, num_envs_per_env_runner=2, rollout_fragment_length=100)
            .learners(num_learners=0)
            .training(train_batch_size_per_learner=400, minibatch_size=200, num_epochs=2)
            .multi_agent(policies={"shared"}, policy_mapping_fn=lambda aid, *a, **k: "shared")
            .debugging(seed=0)
        )
        algo = config.build_algo()
        t0 = time.perf_counter()
        steps = 0
        for _ in range(2):
            result = algo.train()
            steps = result["env_runners"]["num_agent_steps_sampled_lifetime"]
            steps = sum(steps.values()) if isinstance(steps, dict) else steps
            print(f"RLlib iteration: {steps} agent-steps at {time.perf_counter() - t0:.1f} s")
        dt = time.perf_counter() - t0
        print(f"RLlib PPO self-play: {steps} agent-steps in {dt:.1f} s ({steps / dt:.0f} steps/s)")
        assert steps >= 6400  # 2 iterations x 400 env steps (both envs together) x 4 games x 2 agents
        runner = algo.env_runner
        assert runner.num_envs == 2 and len(runner.env.envs) == 2
        module = algo.get_module("shared")
        path = export_onnx(module, tmp_path / "rllib.onnx")
        assert '"onnx:' in coach_play(path)
        algo.stop()
    finally:
        ray.shutdown()


def test_sb3_self_play_learns_to_beat_random_play():
    """The always-run check: within 400,000 agent-steps (16 games x 2 seats, 12,500 game steps
    each) the pair's team score (sparse: 20 per soup delivered) beats random play's by more than
    twice the difference's standard error over 32 held-out games, and so does its training return
    (sparse plus shaped). `COACH_TRAIN_LONG=1` trains 2,000,000 agent-steps."""
    need_module("torch")
    need_module("stable_baselines3")
    import torch
    from stable_baselines3 import PPO

    from coach_kitchen.evaluate import random_act, team_scores
    from coach_kitchen.sb3 import KitchenVecEnv

    torch.set_num_threads(1)
    long = os.environ.get("COACH_TRAIN_LONG") == "1"
    budget = int(os.environ.get("COACH_LEARN_STEPS", 2_000_000 if long else 400_000))
    env = KitchenVecEnv(LAYOUT, num_games=16, encoding="featurized", shaped_reward_coef=1.0)
    model = PPO("MlpPolicy", env, n_steps=200, batch_size=800, n_epochs=4, learning_rate=1e-3,
                gamma=0.99, gae_lambda=0.95, ent_coef=0.01, seed=0, device="cpu")

    def scores(act):
        return (team_scores(act, LAYOUT, num_games=32, seed=1),
                team_scores(act, LAYOUT, num_games=32, seed=1, shaped_reward_coef=1.0))

    rand_sparse, rand = scores(random_act(1))
    before_sparse, before = scores(sb3_act(model))
    t0 = time.perf_counter()
    model.learn(total_timesteps=budget)
    dt = time.perf_counter() - t0
    after_sparse, after = scores(sb3_act(model))
    print(json.dumps({
        "budget_agent_steps": budget, "train_seconds": round(dt, 1),
        "agent_steps_per_s": round(model.num_timesteps / dt),
        "team_return_sparse_plus_shaped": {"random": rand.mean(), "before": before.mean(),
                                           "after": after.mean()},
        "team_score_sparse": {"random": rand_sparse.mean(), "before": before_sparse.mean(),
                              "after": after_sparse.mean()},
    }))
    se = np.sqrt(after.var(ddof=1) / len(after) + rand.var(ddof=1) / len(rand))
    assert after.mean() > rand.mean() + 2 * se, (after.mean(), rand.mean(), se)
    se = np.sqrt(after_sparse.var(ddof=1) / 32 + rand_sparse.var(ddof=1) / 32)
    assert after_sparse.mean() > rand_sparse.mean() + 2 * se, (after_sparse.mean(), se)
