#!/usr/bin/env python3
"""CPU time (user + sys, from getrusage of the child, microsecond resolution) of a command,
median and range over N runs: the start-up cost of `evtraj --version` (issue 15: <= 20 ms).

    bench/startup_cpu.py [--runs 20] [--] COMMAND...     e.g. bench/startup_cpu.py build/bench/evtraj --version
"""
import argparse
import os
import resource
import statistics
import subprocess


def cpu_ms(command):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return 1000 * ((after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("command", nargs="+")
    args = parser.parse_args()
    cpu_ms(args.command)  # warm the page cache
    runs = sorted(cpu_ms(args.command) for _ in range(args.runs))
    print(f"{' '.join(args.command)}: CPU ms median {statistics.median(runs):.1f}, "
          f"min {runs[0]:.1f}, max {runs[-1]:.1f} over {args.runs} runs "
          f"(load {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
