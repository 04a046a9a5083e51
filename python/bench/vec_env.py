"""Speed of the learning environments (python/README.md, "Batched envs (VecEnv)", "Speed").

    python python/bench/vec_env.py [--rounds 7] [--vmas]

Times whole ``step`` calls, observations and rewards included, with zero
actions, in interleaved rounds (the variants take turns; each round a fresh,
warmed-up env), and prints the median of each:

- ``VecEnv`` of E = 1,024 envs of ``scenarios/learn_swarm10.toml`` (10 robots,
  dt 0.01 s, 10 simulation steps per env step) on ideal, with 1 and with 2
  threads: robot-steps/s (E x 10 robots x 10 steps per call), and the ratio;
- the PettingZoo ``parallel_env`` on a 1,024-robot grid (32 x 32 at 20 m,
  dt 0.01 s) on ideal, with 1 and 2 threads: env steps/s.

``--vmas`` also times VMAS's ``flocking`` scenario on the CPU (torch, one
thread) at 10 agents x 1,024 envs in the same rounds, in agent env-steps/s
(one agent's env step; a VecEnv env step is 10 simulation steps, so its
agent env-steps/s are its robot-steps/s / 10). It needs ``vmas`` and
``torch``, which are not dependencies of swarmfind; ``--install-vmas`` runs
``pip install vmas torch`` first.
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import swarmfind
from controller_overhead import grid
from swarmfind.env import parallel_env

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SWARM10 = os.path.join(REPO, "scenarios", "learn_swarm10.toml")
GRID_1024 = grid(32, 32)  # 1,024 robots, dt 0.01 s
E = 1024


def time_vec(threads: int, calls: int) -> float:
    """Robot-steps/s of VecEnv.step over `calls` calls."""
    v = swarmfind.VecEnv(SWARM10, E, backend="ideal", threads=threads, copy=False)
    v.reset(seed=0)
    a = np.zeros((E, v.n_agents, 2), np.float32)
    v.step(a)
    t = time.perf_counter()
    for _ in range(calls):
        v.step(a)
    dt = time.perf_counter() - t
    return calls * E * v.n_agents * v.options.steps_per_action / dt


def time_parallel(threads: int, calls: int) -> float:
    """Env steps/s of the 1,024-agent PettingZoo env over `calls` calls."""
    env = parallel_env(GRID_1024, backend="ideal", threads=threads)
    env.reset(seed=0)
    actions = {a: np.zeros(2, np.float32) for a in env.agents}
    env.step(actions)
    t = time.perf_counter()
    for _ in range(calls):
        env.step(actions)
    return calls / (time.perf_counter() - t)


def time_vmas(calls: int) -> float:
    """Agent-steps/s of VMAS flocking, 10 agents x 1,024 envs, CPU, one thread."""
    import torch
    import vmas

    torch.set_num_threads(1)
    env = vmas.make_env("flocking", num_envs=E, device="cpu", continuous_actions=True, n_agents=10, seed=0)
    env.reset()
    actions = [torch.zeros((E, 2)) for _ in env.agents]
    env.step(actions)
    t = time.perf_counter()
    for _ in range(calls):
        env.step(actions)
    return calls * E * len(env.agents) / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--vmas", action="store_true", help="also time VMAS (needs vmas and torch)")
    ap.add_argument("--install-vmas", action="store_true", help="pip install vmas torch, then time it")
    args = ap.parse_args()
    if args.install_vmas:
        subprocess.run([sys.executable, "-m", "pip", "install", "vmas", "torch"], check=True)
        args.vmas = True
    variants = {
        "VecEnv 1024 x 10, 1 thread (robot-steps/s)": lambda: time_vec(1, 40),
        "VecEnv 1024 x 10, 2 threads (robot-steps/s)": lambda: time_vec(2, 40),
        "parallel_env 1024 agents, 1 thread (env steps/s)": lambda: time_parallel(1, 60),
        "parallel_env 1024 agents, 2 threads (env steps/s)": lambda: time_parallel(2, 60),
    }
    if args.vmas:
        variants["VMAS flocking 10 x 1024, 1 thread (agent-steps/s)"] = lambda: time_vmas(5)
    results = {k: [] for k in variants}
    for r in range(args.rounds):
        names = list(variants) if r % 2 == 0 else list(reversed(variants))
        for k in names:
            results[k].append(variants[k]())
        print(f"round {r + 1}/{args.rounds} done, load {os.getloadavg()[0]:.2f}", file=sys.stderr, flush=True)
    med = {k: statistics.median(v) for k, v in results.items()}
    for k, m in med.items():
        lo, hi = min(results[k]), max(results[k])
        print(f"{k:55s} median {m:14,.0f}   (min {lo:,.0f}, max {hi:,.0f})")
        if k.startswith("VecEnv"):
            # An env step of one agent is steps_per_action (10) robot-steps: VMAS's unit.
            print(f"{'   = agent env-steps/s (robot-steps / 10)':55s} median {m / 10:14,.0f}")
    keys = list(variants)
    ratios = [b / a for a, b in zip(results[keys[0]], results[keys[1]])]
    print(f"VecEnv 2 threads / 1 thread: median of per-round ratios {statistics.median(ratios):.2f}")
    ratios = [b / a for a, b in zip(results[keys[2]], results[keys[3]])]
    print(f"parallel_env 2 threads / 1 thread: median of per-round ratios {statistics.median(ratios):.2f}")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
