"""A policy-gradient loop in plain numpy on swarmfind.VecEnv.

    python examples/python/train.py [--iterations 60] [--envs 64] [--out curve.csv] [--plot curve.png]

Every robot runs the same linear Gaussian policy on its own observation,
``a = W o / scale + sigma * noise`` (an extra force on top of the paper's
controller, ``action_mode="extra"``), and W is trained by REINFORCE: each
iteration plays one episode of ``--horizon`` env steps in each of ``--envs``
envs at once, takes every robot's discounted return-to-go, subtracts the
batch's mean at each time step, and moves W by Adam along the normalised
advantage times the gradient of the log-probability. No deep-learning framework: the
batch of (E, N, W) observations is one numpy array.

Prints one line per iteration (the mean return of a robot over its episode);
``--out`` writes them as CSV, ``--plot`` draws them (needs matplotlib).
"""

import argparse
import csv
import os

import numpy as np

import swarmfind

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=os.path.join(REPO, "scenarios", "learn_swarm10.toml"))
    ap.add_argument("--iterations", type=int, default=60)
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--horizon", type=int, default=50, help="env steps per episode (0.1 s each)")
    ap.add_argument("--lr", type=float, default=0.3, help="Adam's step size")
    ap.add_argument("--sigma", type=float, default=2.0, help="exploration noise, N")
    ap.add_argument("--gamma", type=float, default=0.98)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=None, help="the VecEnv's threads (default: every core)")
    ap.add_argument("--out", help="write the learning curve as CSV")
    ap.add_argument("--plot", help="draw the learning curve (needs matplotlib)")
    args = ap.parse_args()

    env = swarmfind.VecEnv(
        args.scenario,
        args.envs,
        threads=args.threads,
        backend="ideal",
        max_cycles=args.horizon,
        reset_jitter=5.0,
        autoreset=False,
        copy=False,
    )
    rng = np.random.default_rng(args.seed)
    width = env.options.width
    # Observations are metres and m/s; scaled to about 1 for the linear policy.
    scale = 50.0
    w = np.zeros((2, width))
    m, v = np.zeros_like(w), np.zeros_like(w)
    curve = []
    for it in range(args.iterations):
        obs, _ = env.reset(seed=args.seed + it * args.envs)
        observations, noises, rewards = [], [], []
        for _ in range(args.horizon):
            o = obs / scale
            noise = rng.standard_normal((args.envs, env.n_agents, 2))
            action = o @ w.T + args.sigma * noise
            obs, r, term, trunc, _ = env.step(action)
            observations.append(o.copy())
            noises.append(noise)
            rewards.append(r.copy())
            if (term | trunc).any():  # every env ends at max_cycles; one that fails ends the batch
                break
        rew = np.array(rewards)  # (T, E, N)
        ret = np.zeros_like(rew)
        g = np.zeros(rew.shape[1:])
        for t in range(len(rew) - 1, -1, -1):
            g = rew[t] + args.gamma * g
            ret[t] = g
        adv = ret - ret.mean(axis=(1, 2), keepdims=True)
        adv /= adv.std() + 1e-8
        # d log N(a; W o, sigma^2) / dW = (a - W o) o^T / sigma^2 = noise o^T / sigma
        grad = np.einsum("tenk,ten,tenw->kw", np.array(noises), adv, np.array(observations))
        grad /= adv.size * args.sigma
        # Adam, ascending.
        m = 0.9 * m + 0.1 * grad
        v = 0.999 * v + 0.001 * grad**2
        w += args.lr * (m / (1 - 0.9 ** (it + 1))) / (np.sqrt(v / (1 - 0.999 ** (it + 1))) + 1e-8)
        mean_return = float(rew.sum(axis=0).mean())
        curve.append((it + 1, mean_return))
        print(f"iteration {it + 1:3d}: mean return of a robot {mean_return:10.1f}", flush=True)

    if args.out:
        with open(args.out, "w", newline="") as f:
            out = csv.writer(f)
            out.writerow(["iteration", "mean_return"])
            out.writerows(curve)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        its, returns = zip(*curve)
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.plot(its, returns)
        ax.set_xlabel("iteration")
        ax.set_ylabel("mean return of a robot")
        ax.set_title(f"REINFORCE on VecEnv: {args.envs} envs x {env.n_agents} robots")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=100)


if __name__ == "__main__":
    main()
