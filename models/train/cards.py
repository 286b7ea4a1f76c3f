"""Writes the model card of every PPO model trained by ``zoo.py`` with ``coach model-card make``
(the figures are measured there, by ``coach play``'s games; nothing is typed in): the command that
made the model is read from its ONNX metadata (``coach.ppo.command``), the budget from its learning
curve (``models/train/curves/<name>.jsonl``).

    python models/train/cards.py COACH_BINARY [--nice N] [NAME ...]     # default: every curve's model

``--nice N``: the niceness the runs were trained at, for the cards' budget line (default 5, the
zoo's first runs; ppo_bc_teaching_kitchen was trained at 0).
"""

import json
import pathlib
import subprocess
import sys

import onnx

OLD = {"cramped_room", "asymmetric_advantages", "coordination_ring", "forced_coordination",
       "counter_circuit"}


def main():
    coach, names, nice = sys.argv[1], sys.argv[2:], 5
    if names[:1] == ["--nice"]:
        nice, names = int(names[1]), names[2:]
    curves = sorted(pathlib.Path("models/train/curves").glob("*.jsonl"))
    for f in curves:
        name = f.stem
        if names and name not in names:
            continue
        lines = [json.loads(x) for x in f.read_text().splitlines()]
        head, done = lines[0], lines[-1]
        if not done.get("done"):
            sys.exit(f"{f}: the run did not finish")
        model = f"models/{name}.onnx"
        meta = {p.key: p.value for p in onnx.load(model).metadata_props}
        kind, stem = name[:6], name[7:]
        partner = head["partner"].split(":", 1)[-1].split("?")[0]
        who = "self-play" if kind == "ppo_sp" else "the train-split BC human model as its partner"
        if kind == "ppo_bc" and stem not in OLD:
            who = (f"{partner} as its partner (BC of the 2019 human data of all five 2019 layouts, "
                   "old dynamics; no human data exists on this layout)")
        dyn = "old" if head["dynamics"] == "old" else "new"
        extra = ""
        if head.get("cook_shaped") or head.get("start_fraction"):
            extra = (f", with a shaped reward of {head['cook_shaped']:g} per full pot started "
                     "cooking (annealed with the rest of the shaping) and "
                     f"{head['start_fraction']:.0%} of the training games from {head['start']} "
                     "start states (the scores are from the layout's start state)")
        mix = head.get("mix")
        if mix:
            last = done["agent_steps"] - sum(x["agent_steps"] for x in mix["phases"][:-1])
            extra += (f"; a partner mix: `{mix['agent']}` partnered {mix['share']:.0%} of each "
                      "seat's training games at first, falling in whole games to none by "
                      f"{mix['until']:.0%} of the budget, so the last {last:,} agent-steps were with "
                      "the BC partner alone")
        if head.get("init_policy"):
            extra += f"; started from the policy of {head['init_policy']}"
        args = [coach, "model-card", "make", model, "--kind", kind,
                "--summary", f"PPO (Stable-Baselines3, featurized MLP) trained by {who} on "
                f"{stem}, {dyn} dynamics, {done['agent_steps']:,} agent-steps{extra}: a "
                "small-budget zoo partner, not Carroll et al.'s training.",
                "--made-by", meta["coach.ppo.command"], "--seed", str(head["seed"]),
                "--budget", f"{done['agent_steps']} agent-steps, {done['wall_seconds']} s wall "
                f"({done['agent_steps_per_s']} agent-steps/s) on the shared 2-core machine at "
                f"nice {nice} beside other builds",
                "--episodes", "10"]
        if kind == "ppo_bc":
            args += ["--partner", partner]
        if stem in OLD:
            args += ["--h-proxy", f"models/bc_{stem}_human2019_test.onnx"]
        else:
            # No human data on the layout: the test-split BC of all five 2019 layouts.
            args += ["--h-proxy", "models/bc_all_human2019_test.onnx"]
        print(" ".join(args[:5]), flush=True)
        subprocess.run(args, check=True)


if __name__ == "__main__":
    main()
