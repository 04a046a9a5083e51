"""Speed-up of swarmfind.sweep with jobs=2 over jobs=1 (python/README.md, "Sweeps").

    python python/bench/sweep_jobs.py [--rounds 5]

A sweep of 8 runs of scenarios/paper_fig8_9.toml (4 seeds x 2 initial jitters,
its 1,500 s each, ideal backend), timed whole, in interleaved rounds, under the
built-in controller (jobs on threads) and under the paper's controller called
from Python (jobs on forked processes); prints the median wall time of each
and the median of the per-round ratios jobs=1 / jobs=2.
"""

import argparse
import os
import statistics
import time

import swarmfind

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SWEEP = {
    "base": "scenarios/paper_fig8_9.toml",
    "seeds": [1, 2, 3, 4],
    "grid": {"initial_jitter": [0.5, 2.0]},
}


def timed(jobs: int, python: bool) -> float:
    controller = None
    if python:
        dh = swarmfind.DangHorn(os.path.join(REPO, "scenarios", "paper_fig8_9.toml"))
        controller = dh.forces
    t = time.perf_counter()
    swarmfind.sweep(SWEEP, backend="ideal", controller=controller, jobs=jobs, base_dir=REPO)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    timed(1, False)  # warm-up: imports pandas, pages the binary in
    for python, what in ((False, "built-in controller, threads"), (True, "Python controller, processes")):
        one, two = [], []
        for r in range(args.rounds):
            if r % 2:
                two.append(timed(2, python))
                one.append(timed(1, python))
            else:
                one.append(timed(1, python))
                two.append(timed(2, python))
        ratio = statistics.median(a / b for a, b in zip(one, two))
        print(
            f"{what}: jobs=1 {statistics.median(one):.3f} s, jobs=2 {statistics.median(two):.3f} s, "
            f"speed-up {ratio:.2f} (median of {args.rounds} rounds)"
        )
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
