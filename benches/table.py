#!/usr/bin/env python3
"""Turns the output of `cargo bench --bench step` into the README's performance table.

Usage: cargo bench --bench step 2>&1 | tee bench.txt; python3 benches/table.py bench.txt [more.txt ...]

Reads criterion's median (the middle of its three `time:` figures) for every
group/N and prints, per N and backend, the time per step, robot-steps per second
and the ratio to bare rapier. Given several runs (files, or runs appended to one
file), each bench's k-th figure belongs to round k: the table shows the median
over rounds of each time, and of each round's ratio to that round's bare rapier,
then lists every round's rapier / bare-rapier ratio.
"""
import re
import statistics
import sys

UNIT = {"ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}
runs = {}
for path in sys.argv[1:]:
    text = open(path, encoding="utf-8").read()
    for m in re.finditer(r"^(\S+)/(\d+)\s*\n?\s*time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]", text, re.M):
        runs.setdefault((m.group(1), int(m.group(2))), []).append(float(m.group(3)) * UNIT[m.group(4)])


def fmt(t):
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)):
        if t >= scale:
            return f"{t / scale:.3g} {unit}"
    return f"{t:.3g} s"


def ratios(group, n):
    """Per-round ratios of `group` to bare rapier, over the rounds both have."""
    t, bare = runs.get((group, n), []), runs.get(("bare_rapier_step", n), [])
    return [a / b for a, b in zip(t, bare)]


rows = [("ideal", "ideal_step"), ("rapier", "rapier_step"), ("rapier (sensors)", "rapier_step_sensors"),
        ("bare rapier", "bare_rapier_step"), ("sensing, ideal", "sensing_ideal"),
        ("sensing, rapier", "sensing_rapier"), ("rapier BVH re-query", "rapier_query"),
        ("controller", "controller")]
sizes = sorted({n for (_, n) in runs})
print("| N | what | time per step | robot-steps/s | ratio to bare rapier |")
print("|---|---|---|---|---|")
for n in sizes:
    for label, group in rows:
        if (group, n) not in runs:
            continue
        t = statistics.median(runs[(group, n)])
        r = ratios(group, n)
        ratio = f"{statistics.median(r):.2f}" if r else "-"
        print(f"| {n:,} | {label} | {fmt(t)} | {n / t / 1e6:.2f} M | {ratio} |")
rounds = max(len(v) for v in runs.values()) if runs else 0
if rounds > 1:
    print(f"\nrapier / bare rapier in each of {rounds} rounds:")
    for n in sizes:
        r = ratios("rapier_step", n)
        if r:
            print(f"- {n:,}: " + ", ".join(f"{x:.2f}" for x in r) + f" (median {statistics.median(r):.2f})")
