"""Measures the per-step overhead of a Python controller (README "Python").

    python python/bench/controller_overhead.py [--rounds 15]

For 10 and 1,000 robots (a grid at r0 = 20 m, dt = 0.01 s) and each backend,
times `Simulation.step(S)` under two controllers in interleaved rounds (the
variants take turns, a fresh warmed-up simulation each time), by the process's
CPU time (steadier than wall time on a shared machine), and prints the median
time per step of each and the Python controller's overhead over the built-in
one (median minus median):

- builtin: the scenario's controller in Rust (GIL released);
- python_danghorn: `lambda state: dh.forces(state)`, the paper's forces through
  Python.

Both give the same trajectories to the bit, so the difference is the cost of
going through Python: copying the state out, the call, the arrays, the copy back.
"""

import argparse
import statistics
import time

import swarmfind


def grid(rows: int, cols: int) -> str:
    return f"""
name = "grid {rows}x{cols}"
duration = 1000.0
dt = 0.01
[[robot_groups]]
kind = "grid"
origin = [0.0, 0.0]
spacing = 20.0
rows = {rows}
cols = {cols}
[target]
kind = "linear"
p0 = [{10 * cols}.0, {20 * rows + 500}.0]
velocity = [0.3, -0.2]
"""


def per_step(scenario, backend, controller, steps):
    sim = swarmfind.Simulation(scenario, backend=backend, controller=controller)
    sim.step(10)  # warm up
    t0 = time.process_time()
    sim.step(steps)
    return (time.process_time() - t0) / steps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=15)
    args = ap.parse_args()
    for n, (rows, cols), steps in [(10, (2, 5), 3000), (1000, (25, 40), 500)]:
        s = swarmfind.load(grid(rows, cols))
        dh = swarmfind.DangHorn(s)
        variants = {
            "builtin": None,
            "python_danghorn": lambda state: dh.forces(state),
        }
        for backend in ["ideal", "rapier"]:
            times = {k: [] for k in variants}
            for _ in range(args.rounds):
                for k, c in variants.items():
                    times[k].append(per_step(s, backend, c, steps))
            med = {k: statistics.median(v) for k, v in times.items()}
            line = ", ".join(f"{k} {med[k] * 1e6:.1f} us" for k in variants)
            over = ", ".join(
                f"{k} +{(med[k] - med['builtin']) * 1e6:.1f} us ({med[k] / med['builtin']:.2f}x)"
                for k in variants
                if k != "builtin"
            )
            print(f"{n:>5} robots, {backend:>6}: per step {line}; overhead {over}")


if __name__ == "__main__":
    main()
