"""PPO self-play on a coach kitchen with Stable-Baselines3 over the batched path, printing a
learning curve (agent-steps, wall seconds, team score of 32 held-out self-play games) and exporting
the policy to coach's ONNX contract for `coach play`.

    pip install "./python[sb3]" torch
    python python/examples/train_selfplay.py --steps 2000000 --out ppo.onnx
    coach play --layout cramped_room --agents onnx:ppo.onnx,onnx:ppo.onnx --out game.jsonl

Figures of a run on the 2-core machine are in docs/python.md ("Training").
"""

import argparse
import json
import time

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

from coach_kitchen.evaluate import random_act, team_scores
from coach_kitchen.sb3 import KitchenVecEnv, export_onnx


def act(model):
    return lambda obs: model.predict(obs, deterministic=False)[0]


class Curve(BaseCallback):
    """Every `every` agent-steps, the mean team score of held-out self-play games."""

    def __init__(self, layout, every, t0):
        super().__init__()
        self.layout, self.every, self.t0, self.next = layout, every, t0, every

    def _on_step(self):
        if self.num_timesteps >= self.next:
            self.next += self.every
            s = team_scores(act(self.model), self.layout, num_games=32, seed=1)
            print(json.dumps({"agent_steps": self.num_timesteps,
                              "seconds": round(time.perf_counter() - self.t0, 1),
                              "team_score_mean": s.mean(), "team_score_std": round(s.std(), 1)}),
                  flush=True)
        return True


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--layout", default="cramped_room")
    p.add_argument("--steps", type=int, default=2_000_000, help="agent-steps (two per game step)")
    p.add_argument("--games", type=int, default=16)
    p.add_argument("--shaped", type=float, default=1.0, help="shaped-reward coefficient")
    p.add_argument("--every", type=int, default=200_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="ppo_selfplay.onnx")
    args = p.parse_args()
    torch.set_num_threads(1)
    env = KitchenVecEnv(args.layout, num_games=args.games, encoding="featurized",
                        shaped_reward_coef=args.shaped)
    model = PPO("MlpPolicy", env, n_steps=200, batch_size=800, n_epochs=4, learning_rate=1e-3,
                gamma=0.99, gae_lambda=0.95, ent_coef=0.01, seed=args.seed, device="cpu")
    r = team_scores(random_act(1), args.layout, num_games=32, seed=1)
    print(json.dumps({"random_play_team_score_mean": r.mean()}))
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps, callback=Curve(args.layout, args.every, t0))
    dt = time.perf_counter() - t0
    print(json.dumps({"agent_steps": model.num_timesteps, "seconds": round(dt, 1),
                      "agent_steps_per_s": round(model.num_timesteps / dt)}))
    export_onnx(model, args.out, encoding="featurized")
    print(f"wrote {args.out}: coach play --layout {args.layout} "
          f"--agents onnx:{args.out},onnx:{args.out} --out game.jsonl")


if __name__ == "__main__":
    main()
