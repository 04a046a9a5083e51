#!/usr/bin/env python3
"""Turns the output of `cargo bench --bench step` into the README's performance table.

Usage: cargo bench --bench step 2>&1 | tee bench.txt; python3 benches/table.py bench.txt
Reads criterion's median (the middle of its three `time:` figures) for every
group/N, and prints per N and backend: time per step, robot-steps per second,
and the ratio to bare rapier measured in the same run.
"""
import re
import sys

UNIT = {"ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}
text = open(sys.argv[1], encoding="utf-8").read()
median = {}
for m in re.finditer(r"^(\S+)/(\d+)\s*\n?\s*time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]", text, re.M):
    median[(m.group(1), int(m.group(2)))] = float(m.group(3)) * UNIT[m.group(4)]

def fmt(t):
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)):
        if t >= scale:
            return f"{t / scale:.3g} {unit}"
    return f"{t:.3g} s"

rows = [("ideal", "ideal_step"), ("rapier", "rapier_step"), ("rapier (sensors)", "rapier_step_sensors"),
        ("bare rapier", "bare_rapier_step"), ("sensing, ideal", "sensing_ideal"),
        ("sensing, rapier", "sensing_rapier"), ("rapier BVH re-query", "rapier_query"),
        ("controller", "controller")]
print("| N | what | time per step | robot-steps/s | ratio to bare rapier |")
print("|---|---|---|---|---|")
for n in sorted({n for (_, n) in median}):
    bare = median.get(("bare_rapier_step", n))
    for label, group in rows:
        t = median.get((group, n))
        if t is None:
            continue
        ratio = f"{t / bare:.2f}" if bare else "-"
        print(f"| {n:,} | {label} | {fmt(t)} | {n / t / 1e6:.2f} M | {ratio} |")
