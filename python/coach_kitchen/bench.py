"""Steps per second of ``VectorKitchen`` against the Python reference, timed in the same run.

Usage: ``python -m coach_kitchen.bench [--layout L] [--seconds S] [--sizes 1,64,1024,4096]
[--threads 1,2] [--table all|vector|partner] [--repeat K] [--no-reference] [--jaxmarl-python PYTHON]``

For every N, thread count and encoding (none, lossless uint8, featurized float32) it steps
``VectorKitchen`` with seeded random actions for about S seconds and prints env-steps per second
(N kitchens stepped once = N steps). The same run times the reference's ``OvercookedEnv.step`` and
its ``featurize_state`` and ``lossless_state_encoding`` (needs ``overcooked_ai``), and JaxMARL's
overcooked with ``jit(vmap(step))`` on CPU when ``--jaxmarl-python`` names an interpreter with ``jax``
and ``jaxmarl`` (their own venv: jax needs numpy 2, overcooked_ai numpy < 2), pinned to one core with
``taskset`` for the 1-thread rows, timed just before the row it is compared with. Ratios are against
those baselines; the last column is the 1-minute load average after the row.

A second table times the learner-plus-partner path: ``VectorKitchen(..., partner="greedy")`` with
seeded random learner actions, the partner's decisions made in Rust inside the same call, against a
Python loop over the same games of ``Bot.act`` (the partner) and ``Kitchen.step`` (plus
``Kitchen.featurize`` for the featurized column), timed right before each row; the ratio is the
batched rate over the loop's. ``--table partner`` prints only that table; ``--repeat K`` times each of
its cells K times, loop and batched alternating, and prints medians with the ratio's range.
"""

import argparse
import json
import os
import random
import shutil
import statistics
import subprocess
import sys
import time
import warnings

import numpy as np


def timed(fn, seconds):
    """Calls ``fn`` (which returns how many steps it did) until ``seconds`` pass; steps per second."""
    fn()
    steps, t0 = 0, time.perf_counter()
    while True:
        steps += fn()
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return steps / dt


def bench_vector(layout, n, threads, encoding, seconds):
    from coach_kitchen import VectorKitchen

    dtype = "uint8" if encoding == "lossless" else None
    env = VectorKitchen(layout, n, encoding=encoding, threads=threads, dtype=dtype)
    return timed_steps(env, n, (n, 2), seconds)


def bench_partner(layout, n, threads, encoding, seconds):
    """Steps/s of ``n`` games of a random learner beside native greedy partners."""
    from coach_kitchen import VectorKitchen

    env = VectorKitchen(layout, n, encoding=encoding, threads=threads, partner="greedy")
    return timed_steps(env, n, n, seconds)


def timed_steps(env, n, shape, seconds):
    """Steps/s of the ``n`` games of ``env`` stepped with 16 seeded random action batches of
    ``shape`` in turn, 8 calls a run."""
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    batches = [rng.integers(0, 6, size=shape, dtype=np.int64) for _ in range(16)]
    k = [0]

    def run():
        for _ in range(8):
            env.step(batches[k[0] % 16])
            k[0] += 1
        return 8 * n

    return timed(run, seconds)


def bench_partner_loop(layout, n, encoding, seconds):
    """Steps/s of the same ``n`` games stepped by a Python loop of ``Bot.act`` and ``Kitchen.step``
    (``Kitchen.featurize`` too when ``encoding`` is featurized)."""
    from coach_kitchen import Bot, Kitchen

    ks = [Kitchen(layout) for _ in range(n)]
    bots = [Bot("greedy", k, seed=i) for i, k in enumerate(ks)]
    rnd = random.Random(0)
    mine = [rnd.randrange(6) for _ in range(1024)]
    j = [0]

    def run():
        for k, b in zip(ks, bots):
            if k.timestep >= 400:
                k.reset()
                b.reset()
            k.step([mine[j[0] % 1024], b.act(k, 1)], return_state=False)
            if encoding == "featurized":
                k.featurize()
            j[0] += 1
        return n

    return timed(run, seconds)


def reference_baselines(layout, seconds):
    """Steps/s of the reference's OvercookedEnv and encodings/s of its two encodings."""
    warnings.filterwarnings("ignore")
    from overcooked_ai_py.mdp.actions import Action
    from overcooked_ai_py.mdp.overcooked_env import OvercookedEnv
    from overcooked_ai_py.mdp.overcooked_mdp import OvercookedGridworld
    from overcooked_ai_py.planning.planners import NO_COUNTERS_PARAMS, MotionPlanner

    mdp = OvercookedGridworld.from_layout_name(layout)
    env = OvercookedEnv.from_mdp(mdp, horizon=400, info_level=0)
    rnd = random.Random(0)

    def step():
        for _ in range(100):
            if env.is_done():
                env.reset()
            joint = (Action.ALL_ACTIONS[rnd.randrange(6)], Action.ALL_ACTIONS[rnd.randrange(6)])
            env.step(joint)
        return 100

    out = {"env_step": timed(step, seconds)}

    class PlannerOnly:
        motion_planner = MotionPlanner(mdp, counter_goals=NO_COUNTERS_PARAMS["counter_goals"])

    states = []
    env.reset()
    for _ in range(400):
        joint = (Action.ALL_ACTIONS[rnd.randrange(6)], Action.ALL_ACTIONS[rnd.randrange(6)])
        env.step(joint)
        states.append(env.state)
    mlam = PlannerOnly()
    i = [0]

    def feat():
        for _ in range(20):
            mdp.featurize_state(states[i[0] % 400], mlam, num_pots=2)
            i[0] += 1
        return 20

    def lossless():
        for _ in range(20):
            mdp.lossless_state_encoding(states[i[0] % 400], horizon=400)
            i[0] += 1
        return 20

    out["featurize_state"] = timed(feat, seconds)
    out["lossless_state_encoding"] = timed(lossless, seconds)
    return out


def jaxmarl_baseline(sizes, seconds):
    """Steps/s of JaxMARL's overcooked (cramped_room, jit(vmap(step)) with observations) by N."""
    import jax
    import jax.numpy as jnp
    import jaxmarl

    env = jaxmarl.make("overcooked")
    out = {}
    for n in sizes:
        keys = jax.random.split(jax.random.PRNGKey(0), n)
        _, states = jax.jit(jax.vmap(env.reset))(keys)

        @jax.jit
        def run(keys, states):
            def body(carry, _):
                keys, states = carry
                k = jax.vmap(lambda key: jax.random.split(key, 4))(keys)
                acts = {
                    a: jax.vmap(lambda key: jax.random.randint(key, (), 0, 6))(k[:, i + 1])
                    for i, a in enumerate(env.agents)
                }
                obs, states, r, d, info = jax.vmap(env.step)(k[:, 3], states, acts)
                return (k[:, 0], states), jnp.sum(r["agent_0"])

            (keys, states), _ = jax.lax.scan(body, (keys, states), None, length=8)
            return keys, states

        cell = [keys, states]

        def go():
            cell[0], cell[1] = run(cell[0], cell[1])
            jax.block_until_ready(cell[1])
            return 8 * n

        out[n] = timed(go, seconds)
    return out


def fmt(x):
    if x >= 1e6:
        return f"{x / 1e6:.2f}M"
    if x >= 1e3:
        return f"{x / 1e3:.1f}k"
    return f"{x:.0f}"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m coach_kitchen.bench", description=__doc__.split("\n")[0])
    p.add_argument("--layout", default="cramped_room")
    p.add_argument("--seconds", type=float, default=0.5)
    p.add_argument("--sizes", default="1,64,1024,4096")
    p.add_argument("--threads", default="1,2")
    p.add_argument("--table", choices=["all", "vector", "partner"], default="all",
                   help="which table to print (partner: learner + greedy against a Python loop)")
    p.add_argument("--repeat", type=int, default=1,
                   help="partner table: rounds per cell, loop and batched alternating; medians "
                        "printed, the ratio's range in brackets (a noisy machine needs 3 or more)")
    p.add_argument("--no-reference", action="store_true")
    p.add_argument("--jaxmarl-python", help="an interpreter with jax and jaxmarl: also time JaxMARL")
    p.add_argument("--jaxmarl-only", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    threads = [int(t) for t in args.threads.split(",")]
    if args.jaxmarl_only:
        print(json.dumps(jaxmarl_baseline(sizes, args.seconds)))
        return 0
    print(f"coach_kitchen bench: layout {args.layout}, ~{args.seconds}s per cell, "
          f"{os.cpu_count()} cpus, load average {', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    ref = None
    if not args.no_reference and args.table != "partner":
        try:
            ref = reference_baselines(args.layout, args.seconds * 2)
        except ImportError as e:
            print(f"reference not timed: overcooked_ai is not installed ({e}); "
                  "pip install 'coach-kitchen[reference]' (overcooked-ai 1.1.0, numpy<2, scipy)")
        except AttributeError as e:
            # overcooked-ai 1.1.0 uses np.Inf, which numpy 2 removed.
            print(f"reference not timed: overcooked_ai 1.1.0 does not run on numpy "
                  f"{np.__version__} ({e}); it needs numpy<2: pip install 'coach-kitchen[reference]'")
    def jaxmarl(n, t):
        """JaxMARL's steps/s at N = n on t cores, timed now (beside the cell it is compared with)."""
        if not args.jaxmarl_python or t > 2:
            return None
        cmd = [args.jaxmarl_python, os.path.abspath(__file__), "--jaxmarl-only",
               "--sizes", str(n), "--seconds", str(args.seconds * 2)]
        if t == 1 and shutil.which("taskset"):
            cmd = ["taskset", "-c", "0"] + cmd
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            print(f"JaxMARL not timed at N={n} on {t} core(s): {r.stderr.strip().splitlines()[-1:]}")
            return None
        return json.loads(r.stdout.strip().splitlines()[-1])[str(n)]

    if ref:
        print(f"reference OvercookedEnv.step: {fmt(ref['env_step'])} steps/s; featurize_state: "
              f"{fmt(ref['featurize_state'])} states/s; lossless_state_encoding: "
              f"{fmt(ref['lossless_state_encoding'])} states/s")
    if args.table != "partner":
        vector_table(args, sizes, threads, ref, jaxmarl)
    if args.table != "vector":
        partner_table(args, sizes, threads)
    return 0


def vector_table(args, sizes, threads, ref, jaxmarl):
    """The first table: VectorKitchen in self-play against the reference and JaxMARL."""
    header = ("| N | threads | no obs | lossless (uint8) | featurized (f32) | JaxMARL | no obs / ref env "
              "| lossless / JaxMARL | featurized / ref featurize | load |")
    print(header)
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in sizes:
        for t in threads:
            # The baseline of each row is timed right before it, under the same load.
            jx = jaxmarl(n, t)
            raw = bench_vector(args.layout, n, t, None, args.seconds)
            ll = bench_vector(args.layout, n, t, "lossless", args.seconds)
            ft = bench_vector(args.layout, n, t, "featurized", args.seconds)
            r1 = f"{raw / ref['env_step']:.0f}x" if ref else "-"
            r2 = f"{ll / jx:.1f}x" if jx else "-"
            r3 = f"{ft / ref['featurize_state']:.0f}x" if ref else "-"
            load = f"{os.getloadavg()[0]:.1f}"
            print(f"| {n} | {t} | {fmt(raw)} | {fmt(ll)} | {fmt(ft)} | {fmt(jx) if jx else '-'} | {r1} "
                  f"| {r2} | {r3} | {load} |", flush=True)
    print()


def partner_table(args, sizes, threads):
    """The second table: learner + native greedy partner against a Python loop of Bot.act.

    Each cell runs ``args.repeat`` rounds, each timing the loop and then the batched path (no
    observations, then featurized); it prints the median rates and the median of the rounds'
    ratios, with their range when there is more than one round."""
    print("learner + greedy partner: VectorKitchen(partner='greedy') against a Python loop of "
          f"Bot.act + Kitchen.step over the same games ({args.repeat} round(s) per cell, medians)")
    print("| N | threads | batched, no obs | Python loop, no obs | ratio | batched, featurized "
          "| Python loop + featurize | ratio | load |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in sizes:
        for t in threads:
            rounds = []
            for _ in range(max(1, args.repeat)):
                loop_raw = bench_partner_loop(args.layout, n, None, args.seconds)
                raw = bench_partner(args.layout, n, t, None, args.seconds)
                loop_ft = bench_partner_loop(args.layout, n, "featurized", args.seconds)
                ft = bench_partner(args.layout, n, t, "featurized", args.seconds)
                rounds.append((raw, loop_raw, ft, loop_ft))
            raw, loop_raw, ft, loop_ft = (statistics.median(c) for c in zip(*rounds))
            load = f"{os.getloadavg()[0]:.1f}"
            print(f"| {n} | {t} | {fmt(raw)} | {fmt(loop_raw)} | {ratio_cell([r[0] / r[1] for r in rounds])} "
                  f"| {fmt(ft)} | {fmt(loop_ft)} | {ratio_cell([r[2] / r[3] for r in rounds])} | {load} |",
                  flush=True)


def ratio_cell(ratios):
    """The median ratio, and its range over the rounds when there are several."""
    m = f"{statistics.median(ratios):.1f}x"
    if len(ratios) > 1:
        m += f" ({min(ratios):.1f}-{max(ratios):.1f})"
    return m


if __name__ == "__main__":
    sys.exit(main())
