#!/usr/bin/env python3
"""Stat requests against routine ones, priorities weighed and ignored (docs/results.md, "Priorities").

Plays hmr_sim on streams with 10 % stat requests (280 requests, both fleets, E and E-10E,
seeds 1-10), once planning every request as routine (--priorities ignore: the same stream) and
once weighing lateness by priority, and prints a Markdown table of medians over the seeds.

    python3 experiments/priorities.py [--build build] [--travel fleet] [ALLOCATOR ...]
"""
import argparse
import itertools
import pathlib
import re
import statistics
import subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROW = re.compile(r"^  (stat|routine)\s+(\d+)\s+(\d+)\s+(\d+)\s+(\d+)\s+([\d.]+) s$", re.M)


def run(sim, fleet, deadlines, seed, priorities, allocator, travel):
    out = subprocess.run([sim, "--fleet", str(ROOT / f"deploy/config/fleet-{fleet}.json"), "--deadlines", deadlines,
                          "--requests", "280", "--seed", str(seed), "--stat-fraction", "0.1",
                          "--priorities", priorities, "--allocator", allocator, "--travel", travel],
                         capture_output=True, text=True, check=True).stdout
    return {m[1]: dict(zip(("requests", "completed", "rejected", "late"), map(int, m.groups()[1:5])),
                       mean=float(m[6])) for m in ROW.finditer(out)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default=str(ROOT / "build"))
    parser.add_argument("--travel", choices=("nominal", "fleet"), default="nominal")
    parser.add_argument("allocators", nargs="*", default=["hmr-odta", "hmr-odta+"])
    args = parser.parse_args()
    sim = str(pathlib.Path(args.build) / "bin/hmr_sim")
    seeds = range(1, 11)
    print("| fleet | DD | allocator | priorities | stat rejected % | stat mean lateness s | routine rejected % "
          "| routine mean lateness s | stat rejected, late / all |")
    print("|---|---|---|---|---|---|---|---|---|")
    for fleet, deadlines, allocator in itertools.product(("er-ua", "ur-ua"), ("E", "E-10E"), args.allocators):
        for priorities in ("ignore", "weigh"):
            runs = [run(sim, fleet, deadlines, s, priorities, allocator, args.travel) for s in seeds]
            median = lambda f: statistics.median(f(r) for r in runs)
            rejected = lambda p: median(lambda r: 100 * r[p]["rejected"] / r[p]["requests"])
            lateness = lambda p: median(lambda r: r[p]["mean"])
            stat = lambda key: sum(r["stat"][key] for r in runs)
            print(f"| {fleet.upper()} | {deadlines} | {allocator} | {priorities} | {rejected('stat'):.1f} "
                  f"| {lateness('stat'):.2f} | {rejected('routine'):.1f} | {lateness('routine'):.2f} "
                  f"| {stat('rejected')}, {stat('late')} / {stat('requests')} |")


if __name__ == "__main__":
    main()
