"""Trains one PPO partner of the zoo (models/README.md) with Stable-Baselines3 on coach_kitchen's
fast path and exports it to coach's ``onnx:`` contract (96 featurized inputs -> 6 logits).

- ``--partner self`` (PPO_SP): self-play, every seat of every game a learner
  (``coach_kitchen.sb3.KitchenVecEnv`` with no partner).
- ``--partner onnx:PATH`` (PPO_BC when PATH is a BC model; any coach agent name works): the partner is
  a native coach agent stepped in Rust inside the same call, one per game; half the games put the
  learner in seat 0 and half in seat 1, so the policy learns both seats.

Reward: the team's sparse reward (20 per soup) plus ``coef`` times the team's shaped reward (the
reference's ``rew_shaping_params``: onion in pot 3, dish pickup 3, soup pickup 5), with ``coef``
annealed linearly from ``--shaped`` to 0 over the first ``--anneal`` of the budget and 0 after it
(human_aware_rl's ``REW_SHAPING_HORIZON`` idea: shaped rewards to get started, sparse to finish).
``--cook-shaped R`` adds R per full pot the team began cooking to the shaped reward (annealed with
it): under the new dynamics cooking starts only when a chef presses interact at a full pot, which the
reference's shaping does not reward, so without it the first soup is hard to find. The kitchen
counts the cooks (``VectorKitchen(cook_starts=True)``); no game rule is copied here.

Curriculum: ``--start random_objects[:P] --start-fraction F`` starts a fraction F of the training
games from seeded random start states (random positions, facings and objects: onions in pots, some
cooking, things in hands and on counters; the reference's ``start_state_fn`` idea). The held-out
games always start from the layout's start state.

Warm start: ``--init-policy MODEL.onnx`` (a policy this script exported, same architecture) sets the
actor's weights from it before training (the value network's trunk is copied from the actor's, its
head starts fresh): e.g. PPO_BC on teaching_kitchen starts from PPO_SP's policy there.

Partner mix: ``--mix AGENT:SHARE --mix-until U`` gives SHARE of each seat's training games a
competent partner (e.g. ``greedy``) instead of ``--partner``, the share falling linearly (in whole
games, one training phase per count) to 0 at U of the budget; from there on the training is with
``--partner`` alone (pure PPO_BC when it is a BC model). The held-out games are always with
``--partner``. The phases are in the curve's head (``mix``).

Every ``--every`` agent-steps it prints (and appends to ``--curve``) one JSON line: the team's mean
sparse score over 20 held-out games with the training partner (stochastic policy, as ``coach play``
samples it). The run is seeded (SB3's seed, the games' partner RNGs), torch uses one thread.

    python models/train/train_ppo.py --layout cramped_room --old-dynamics --partner self \
        --steps 1000000 --seed 0 --out models/ppo_sp_cramped_room.onnx

The budgets, hyperparameters and wall times of the shipped models are in docs/bc.md ("PPO partners").
"""

import argparse
import hashlib
import json
import os
import platform
import sys
import time

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from coach_kitchen.sb3 import KitchenVecEnv, export_onnx

HYPER = dict(n_steps=200, batch_size=800, n_epochs=4, learning_rate=1e-3, gamma=0.99,
             gae_lambda=0.95, clip_range=0.2, ent_coef=0.01, vf_coef=0.5, max_grad_norm=0.5)


class BothSeats(VecEnv):
    """VecEnvs side by side as one SB3 VecEnv: two single-learner ``KitchenVecEnv``s (learner in
    seat 0, then seat 1), so one policy trains in both seats beside the same partner, or games with
    different starts (the curriculum)."""

    def __init__(self, envs):
        self.envs = envs
        e = envs[0]
        super().__init__(sum(x.num_envs for x in envs), e.observation_space, e.action_space)

    @property
    def shaped_reward_coef(self):
        return self.envs[0].shaped_reward_coef

    @shaped_reward_coef.setter
    def shaped_reward_coef(self, v):
        for e in self.envs:
            e.shaped_reward_coef = v

    def seed(self, seed=None):
        out, offset = [], 0
        for e in self.envs:
            out += e.seed(None if seed is None else seed + offset)
            offset += e.num_envs
        return out

    def reset(self):
        return np.concatenate([e.reset() for e in self.envs])

    def step_async(self, actions):
        k = 0
        for e in self.envs:
            e.step_async(actions[k:k + e.num_envs])
            k += e.num_envs

    def step_wait(self):
        parts = [e.step_wait() for e in self.envs]
        return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
                np.concatenate([p[2] for p in parts]), sum((p[3] for p in parts), []))

    def close(self):
        for e in self.envs:
            e.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name, value, indices=None):
        setattr(self, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        raise NotImplementedError(f"env_method({method_name!r})")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(list(self._get_indices(indices)))


def make_env(layout, partner, games, old_dynamics, horizon, coef, cook=0.0, start="fixed",
             start_fraction=0.0, helper=None, helper_games=0, shaped_events=None):
    """The training (or evaluation) VecEnv: self-play over ``games`` games, or ``games`` games with
    a native partner, half with the learner in each seat; ``start_fraction`` of the games (per
    seat) start from ``start``, the others from the layout's start state. With ``helper`` (a coach
    agent name) ``helper_games`` of each seat's games have the helper as the partner instead (the
    partner mix, ``--mix``)."""
    kw = dict(encoding="featurized", horizon=horizon, old_dynamics=old_dynamics,
              shaped_reward_coef=coef, cook_reward=cook)
    if shaped_events is not None:
        kw["shaped_events"] = shaped_events

    def games_of(n, **more):
        k = int(round(n * start_fraction)) if start != "fixed" else 0
        parts = [(n - k, "fixed"), (k, start)]
        envs = [KitchenVecEnv(layout, num_games=m, start=st, **kw, **more) for m, st in parts if m]
        return envs[0] if len(envs) == 1 else BothSeats(envs)

    if partner == "self":
        return games_of(games)
    half = max(1, games // 2)
    if helper and helper_games:
        if helper_games > half:
            raise ValueError(f"helper_games: {helper_games} (at most {half}, the games per seat)")
        groups = [(helper, helper_games), (partner, half - helper_games)]
        return BothSeats([games_of(m, partner=who, learner=s) for s in (0, 1)
                          for who, m in groups if m])
    return BothSeats([games_of(half, partner=partner, learner=s) for s in (0, 1)])


def mix_phases(steps, games, share, until, rollout):
    """The partner mix's schedule: ``[(helper games per seat, agent-steps), ...]``. The helper's share
    of each seat's games falls linearly from ``share`` to 0 at ``until`` of the budget, in whole
    games (one phase per count, each a whole number of rollouts of ``rollout`` agent-steps, so a
    phase ends where the games end when the horizon is twice the rollout); after it the partner is
    the training partner alone."""
    half = max(1, games // 2)
    top = int(round(share * half))
    if top <= 0 or until <= 0:
        return [(0, steps)]
    end = until * steps
    out, done = [], 0
    for k in range(top, 0, -1):
        # helper count k while the linear share (from share at 0 to 0 at end) is above (k - 0.5)/half
        t = end * (1.0 - (k - 0.5) / half / share) if k > 0.5 else end
        t = max(t, 0.0)
        n = int(round((t - done) / (2 * rollout))) * 2 * rollout
        if n > 0:
            out.append((k, n))
            done += n
    out.append((0, max(steps - done, 0)))
    return [(k, n) for k, n in out if n > 0]


def kitchens(env):
    """The ``KitchenVecEnv``s inside ``env`` (nested ``BothSeats``), in order."""
    if isinstance(env, KitchenVecEnv):
        return [env]
    return [k for e in env.envs for k in kitchens(e)]


def team_scores(model, env, horizon, seed, progress=None):
    """Each held-out game's team sparse score, the policy sampling its actions (as coach does);
    with ``progress`` (a dict), also the mean per game of the team's shaped reward (unweighted) and
    of the full pots it began cooking (when the kitchens count them)."""
    env.shaped_reward_coef = 0.0
    env.seed(seed)
    obs = env.reset()
    total = np.zeros(env.num_envs)
    shaped = cooks = 0.0
    games = sum(k.num_games for k in kitchens(env))
    for _ in range(horizon):
        a, _ = model.predict(obs, deterministic=False)
        obs, r, _, _ = env.step(a)
        total += r
        if progress is not None:
            for k in kitchens(env):
                shaped += float(k.kitchen.shaped_rewards.sum())
                cooks += float(np.asarray(k.kitchen.cook_starts).sum())
    if progress is not None:
        progress["team_shaped_mean"] = round(shaped / games, 2)
        progress["cook_starts_mean"] = round(cooks / games, 2)
    # Self-play repeats the team's reward for both seats of a game: count each game once.
    per_game = 2 if isinstance(env, KitchenVecEnv) and env.seats == 2 else 1
    return total[::per_game]


class Schedule(BaseCallback):
    """Anneals the shaped-reward coefficient before each rollout and prints the learning curve."""

    def __init__(self, args, eval_env, t0, curve):
        super().__init__()
        self.args, self.eval_env, self.t0, self.curve = args, eval_env, t0, curve
        self.next = args.every

    def coef(self):
        end = self.args.anneal * self.args.steps
        if end <= 0:
            return 0.0
        return self.args.shaped * max(0.0, 1.0 - self.num_timesteps / end)

    def _on_rollout_start(self):
        self.training_env.shaped_reward_coef = self.coef()

    def _on_step(self):
        if self.args.every and self.num_timesteps >= self.next:
            self.next += self.args.every
            self.report()
        return True

    def report(self):
        progress = {}
        s = team_scores(self.model, self.eval_env, self.args.horizon, seed=10_000,
                        progress=progress)
        line = {"agent_steps": int(self.num_timesteps),
                "seconds": round(time.perf_counter() - self.t0, 1),
                "shaped_coef": round(self.coef(), 4),
                "team_score_mean": float(s.mean()), "team_score_sd": round(float(s.std(ddof=1)), 1),
                "games": len(s), **progress}
        emit(line, self.curve)


def init_policy(model, path):
    """Loads an exported actor (``policy.mlp_extractor.policy_net.*``, ``policy.action_net.*``
    initializers) into ``model``'s policy; the value trunk gets the actor trunk's weights."""
    import onnx
    from onnx import numpy_helper

    got = {i.name[len("policy."):]: torch.from_numpy(numpy_helper.to_array(i).copy())
           for i in onnx.load(path).graph.initializer if i.name.startswith("policy.")}
    want = model.policy.state_dict()
    actor = [k for k in want if k.startswith(("mlp_extractor.policy_net.", "action_net."))]
    missing = [k for k in actor if k not in got or got[k].shape != want[k].shape]
    if missing:
        sys.exit(f"--init-policy {path}: no weights of the right shape for {missing}")
    new = {k: got[k] for k in actor}
    for k in actor:
        if k.startswith("mlp_extractor.policy_net."):
            new[k.replace("policy_net", "value_net")] = got[k].clone()
    model.policy.load_state_dict(new, strict=False)


def emit(line, curve):
    print(json.dumps(line), flush=True)
    if curve:
        with open(curve, "a") as f:
            f.write(json.dumps(line) + "\n")


def tag(path, meta):
    """Adds ``meta`` to the ONNX file's metadata (what made it; coach reads only coach.encoding)."""
    import onnx

    m = onnx.load(path)
    for k, v in meta.items():
        m.metadata_props.add(key=k, value=v)
    onnx.save(m, path)


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--layout", required=True)
    p.add_argument("--old-dynamics", action="store_true",
                   help="cooking starts by itself at three onions (the 2019 data's rules)")
    p.add_argument("--partner", default="self",
                   help="'self' (self-play) or a coach agent name, e.g. onnx:models/bc_X.onnx")
    p.add_argument("--steps", type=int, required=True,
                   help="budget in agent-steps (self-play: two per game step)")
    p.add_argument("--games", type=int, default=16, help="parallel games")
    p.add_argument("--horizon", type=int, default=400)
    p.add_argument("--shaped", type=float, default=1.0, help="starting shaped-reward coefficient")
    p.add_argument("--anneal", type=float, default=0.5,
                   help="fraction of the budget over which the coefficient falls to 0")
    p.add_argument("--cook-shaped", type=float, default=0.0,
                   help="shaped reward per full pot the team began cooking (annealed with --shaped)")
    p.add_argument("--shaped-events", default=None, metavar="EVENT=W,...",
                   help="shape with these kitchen events' weighted counts instead of the "
                   "reference's shaping, e.g. potting_onion=3 (annealed with --shaped)")
    p.add_argument("--start", default="fixed",
                   help="training games' start: fixed, random or random_objects[:P] (curriculum)")
    p.add_argument("--start-fraction", type=float, default=1.0,
                   help="fraction of the training games that use --start (the rest: fixed)")
    p.add_argument("--init-policy", default=None,
                   help="start the actor from this exported policy (.onnx, same architecture)")
    p.add_argument("--mix", default=None, metavar="AGENT:SHARE",
                   help="partner mix: SHARE of each seat's training games have AGENT (e.g. greedy) "
                   "as the partner instead of --partner, falling to 0 by --mix-until")
    p.add_argument("--mix-until", type=float, default=0.5,
                   help="fraction of the budget by which the --mix share has fallen to 0 (the "
                   "rest of the training is with --partner alone)")
    p.add_argument("--every", type=int, default=0, help="learning-curve period (agent-steps)")
    p.add_argument("--eval-games", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--curve", default=None, help="append the JSON lines to this file too")
    p.add_argument("--out", required=True, help="the ONNX file to write")
    args = p.parse_args(argv)

    torch.set_num_threads(1)
    partner = args.partner
    if partner.startswith("onnx:"):
        path = os.path.abspath(partner[5:].split("?")[0])
        if not os.path.isfile(path):
            sys.exit(f"--partner: {path}: no such file")
        partner = "onnx:" + path + partner[5:][len(partner[5:].split("?")[0]):]
    od = True if args.old_dynamics else None
    helper, share, phases = None, 0.0, [(0, args.steps)]
    if args.mix:
        helper, _, share = args.mix.rpartition(":")
        try:
            share = float(share)
        except ValueError:
            share = -1.0
        if not helper or not 0.0 < share <= 1.0:
            sys.exit(f"--mix {args.mix!r}: expected AGENT:SHARE with 0 < SHARE <= 1, e.g. greedy:0.5")
        if partner == "self":
            sys.exit("--mix: needs a --partner (self-play has no partner to mix)")
        phases = mix_phases(args.steps, args.games, share, args.mix_until,
                            HYPER["n_steps"] * 2 * max(1, args.games // 2))

    events = None
    if args.shaped_events:
        events = {}
        for part in args.shaped_events.split(","):
            name, _, w = part.partition("=")
            try:
                events[name.strip()] = float(w)
            except ValueError:
                sys.exit(f"--shaped-events {args.shaped_events!r}: {part!r} is not EVENT=WEIGHT")

    def train_env(k):
        try:
            return make_env(args.layout, partner, args.games, od, args.horizon, args.shaped,
                            args.cook_shaped, args.start, args.start_fraction, helper, k, events)
        except ValueError as e:
            sys.exit(f"--shaped-events: {e}" if "shaped_events" in str(e) else str(e))

    env = train_env(phases[0][0])
    # cook=1 only makes the held-out kitchens count cooks (the curve's cook_starts_mean); their
    # shaped coefficient is 0, so it pays nothing.
    eval_env = make_env(args.layout, partner, args.eval_games, od, args.horizon, 0.0, cook=1.0)
    model = PPO("MlpPolicy", env, seed=args.seed, device="cpu", verbose=0, **HYPER)
    if args.init_policy:
        init_policy(model, args.init_policy)
    head = {"layout": args.layout, "dynamics": "old" if args.old_dynamics else "new",
            "partner": args.partner, "budget_agent_steps": args.steps, "games": args.games,
            "seed": args.seed, "shaped": args.shaped, "anneal": args.anneal,
            "cook_shaped": args.cook_shaped, "start": args.start, "init_policy": args.init_policy,
            "shaped_events": events,
            "start_fraction": args.start_fraction if args.start != "fixed" else 0.0, "ppo": HYPER,
            "mix": ({"agent": helper, "share": share, "until": args.mix_until,
                     "phases": [{"helper_games_per_seat": k, "agent_steps": n} for k, n in phases]}
                    if helper else None),
            "policy": "MlpPolicy 96-64-64 (pi and vf), tanh", "torch_threads": 1,
            "versions": {"python": platform.python_version(), "torch": torch.__version__,
                         "stable_baselines3": __import__("stable_baselines3").__version__}}
    if partner.startswith("onnx:"):
        head["partner_sha256"] = sha256(partner[5:].split("?")[0])
    emit(head, args.curve)
    t0 = time.perf_counter()
    cb = Schedule(args, eval_env, t0, args.curve)
    before = team_scores(model, eval_env, args.horizon, seed=10_000)
    emit({"agent_steps": 0, "team_score_mean": float(before.mean()), "games": len(before)},
         args.curve)
    t0 = cb.t0 = time.perf_counter()
    for i, (k, n) in enumerate(phases):
        if i:
            # The next phase's games (fewer with the helper); seeded, started afresh (a phase ends
            # at a rollout's end, where the games end when the horizon is two rollouts).
            env = train_env(k)
            env.seed(args.seed + 7919 * i)
            model.set_env(env, force_reset=True)
            emit({"agent_steps": int(model.num_timesteps), "mix_phase": i,
                  "helper_games_per_seat": k}, args.curve)
        model.learn(total_timesteps=n, callback=cb, reset_num_timesteps=(i == 0))
    dt = time.perf_counter() - t0
    after = team_scores(model, eval_env, args.horizon, seed=10_000)
    export_onnx(model, args.out, encoding="featurized")
    tag(args.out, {"coach.layout": args.layout, "coach.dynamics": head["dynamics"],
                   "coach.ppo.partner": args.partner, "coach.ppo.seed": str(args.seed),
                   "coach.ppo.agent_steps": str(model.num_timesteps),
                   "coach.ppo.command": "python models/train/train_ppo.py "
                   + " ".join(argv if argv is not None else sys.argv[1:])})
    emit({"done": True, "agent_steps": int(model.num_timesteps), "wall_seconds": round(dt, 1),
          "agent_steps_per_s": round(model.num_timesteps / dt),
          "team_score_before": float(before.mean()), "team_score_after": float(after.mean()),
          "team_score_after_sd": round(float(after.std(ddof=1)), 1), "games": len(after),
          "out": args.out, "out_sha256": sha256(args.out)}, args.curve)


if __name__ == "__main__":
    main()
