"""Trains the zoo's PPO partners one after the other in one process (torch is imported once), with
``train_ppo.py`` (docs/bc.md "PPO partners" has the budgets, wall times and scores).

    python models/train/zoo.py sp                 # PPO_SP: five 2019 layouts (old dynamics) + teaching_kitchen (new)
    python models/train/zoo.py bc                 # PPO_BC: five 2019 layouts, partner models/bc_<L>_human2019.onnx
    python models/train/zoo.py bc teaching_kitchen  # PPO_BC (new dynamics), partner models/bc_all_human2019.onnx
    python models/train/zoo.py sp cramped_room    # some layouts only
    python models/train/zoo.py --steps 400000 --seed 0 sp
    python models/train/zoo.py table              # the runs' figures as Markdown, from the curves

Run from the repository's root. Each run writes ``models/<name>.onnx`` and its learning curve
``models/train/curves/<name>.jsonl`` (replaced).
"""

import argparse
import os
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

OLD = ["cramped_room", "asymmetric_advantages", "coordination_ring", "forced_coordination",
       "counter_circuit"]
LAYOUT = {"counter_circuit": "counter_circuit_o_1order"}
STEPS = {"sp": 400_000, "bc": 300_000}
# teaching_kitchen (new dynamics): a longer budget, a shaped reward for starting a full pot's cook
# (the reference's shaping has none, and PPO_SP found no soup in 1.2M agent-steps without it) and
# half the training games from random start states with random objects (the curriculum). Its
# PPO_BC partner is the BC model of all five 2019 layouts' human data (no human data exists on
# teaching_kitchen; the featurized encoding is layout-independent).
# PPO_BC there: beside that partner alone the learner never found a soup (four runs scored 0,
# docs/bc.md), so its first 60% of training gives the partner's seat to the `delivery` bot (dishes,
# soups, serving; never onions, never starts a pot) in a falling share of the games (all of them at
# first, none from 60% of the budget on: --mix), the shaping anneals over the whole budget, and the
# actor starts from PPO_SP's policy. The last 40% is pure PPO_BC. --every is fixed (the held-out
# games' sampling draws from torch's RNG, so the curve's period is part of the recipe).
TEACHING = {"steps": {"sp": 3_000_000, "bc": 2_000_000},
            "every": {"bc": 250_000},
            "extra": ["--cook-shaped", "5", "--start", "random_objects", "--start-fraction", "0.5"],
            "bc_extra": ["--init-policy", "models/ppo_sp_teaching_kitchen.onnx",
                         "--mix", "delivery:1.0", "--mix-until", "0.6", "--anneal", "1.0"],
            "bc_partner": "models/bc_all_human2019.onnx"}


def table():
    """One Markdown row per learning curve in models/train/curves/: budget, wall time, rate and the
    team score (20 held-out games with the training partner) before, along and after training."""
    import json

    print("| model | layout, dynamics | partner | agent-steps | wall s | agent-steps/s | "
          "team score with the training partner: before → curve → after (sd) |")
    print("|---|---|---|---|---|---|---|")
    for f in sorted(pathlib.Path("models/train/curves").glob("*.jsonl")):
        lines = [json.loads(x) for x in f.read_text().splitlines()]
        head, done = lines[0], lines[-1]
        if not done.get("done"):
            print(f"| {f.stem} | {head['layout']} | unfinished | | | | |")
            continue
        curve = " → ".join(f"{x['team_score_mean']:.1f}" for x in lines[2:-1] if "team_score_mean" in x)
        shipped = "" if pathlib.Path(f"models/{f.stem}.onnx").is_file() else " (not shipped)"
        print(f"| `{f.stem}.onnx`{shipped} | {head['layout']}, {head['dynamics']} | {head['partner']} | "
              f"{done['agent_steps']:,} | {done['wall_seconds']} | {done['agent_steps_per_s']:,} | "
              f"{done['team_score_before']:.1f} → {curve} → **{done['team_score_after']:.1f}** "
              f"({done['team_score_after_sd']}) |")


def main():
    if sys.argv[1:] == ["table"]:
        return table()
    import train_ppo

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("kind", choices=["sp", "bc"])
    p.add_argument("layouts", nargs="*", help="layout stems (default: all of the kind's)")
    p.add_argument("--steps", type=int, default=None, help="agent-steps per run (sp 400k, bc 300k)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    stems = args.layouts or (OLD + ["teaching_kitchen"] if args.kind == "sp" else OLD)
    os.makedirs("models/train/curves", exist_ok=True)
    for stem in stems:
        tk = stem == "teaching_kitchen"
        steps = args.steps or (TEACHING["steps"] if tk else STEPS)[args.kind]
        name = f"ppo_{args.kind}_{stem}"
        curve = f"models/train/curves/{name}.jsonl"
        if os.path.exists(curve):
            os.remove(curve)
        every = TEACHING["every"].get(args.kind) if tk and not args.steps else None
        argv = ["--layout", LAYOUT.get(stem, stem), "--steps", str(steps), "--seed", str(args.seed),
                "--every", str(every or steps // 4), "--curve", curve, "--out", f"models/{name}.onnx"]
        if not tk:
            argv.append("--old-dynamics")
        bc = TEACHING["bc_partner"] if tk else f"models/bc_{stem}_human2019.onnx"
        argv += ["--partner", "self" if args.kind == "sp" else f"onnx:{bc}"]
        if tk:
            argv += TEACHING["extra"] + (TEACHING["bc_extra"] if args.kind == "bc" else [])
        train_ppo.main(argv)


if __name__ == "__main__":
    main()
