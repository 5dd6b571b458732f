"""
Speed against an earlier commit, measured in one sitting: real-time factors and their ratios.

Run: .venv/bin/python bench/bench_against.py [--baseline REV] [--rounds N] [--steps N]
                                             [--duration S] [--skip-dds]
Checks REV (default 49c05df) out into a temporary git worktree and measures it and this tree
alternately, round after round, with each tree's own benchmark scripts and code (the other
tree's packages come first on PYTHONPATH; the virtual environment is this one):
- in process: ``bench_walk.py`` (the shipped gait with a 2 N hand force) and the steering
  scenario in one process (sensors, reconstruction, leader; ``walk_scenario``, 10 s sim);
- ``bench_dds.py --compose`` and ``bench_dds.py`` (three processes), recording on.
Prints every round's figures, then the medians and the ratios (this tree / REV).
"""
from __future__ import annotations

import argparse
from contextlib import contextmanager
import os
from pathlib import Path
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

ROOT = Path(__file__).resolve().parents[1]
KERNEL_SOURCE = Path("ros2_ws/src/biped_description/src")
KERNEL_DIR = Path("ros2_ws/src/biped_description/biped_description")
SCENARIO_LOOP = """
import dataclasses, time
from biped_bringup.in_process import walk_scenario
from biped_bringup.scenario import load_scenario
from biped_description.model import load_biped
scenario = dataclasses.replace(load_scenario(), duration=10.0)
biped = load_biped()
started = time.perf_counter()
result, _ = walk_scenario(scenario, biped, record=False)
print(f"scenario in process {result.final.t / (time.perf_counter() - started):.2f}x")
"""
FIGURES = {
    "in process, gait with 2 N (bench_walk)": (
        ["bench/bench_walk.py", "--repeat", "1"], r"2 N hand force .*?([\d.]+)x real time"),
    "in process, steering scenario": (["-c", SCENARIO_LOOP], r"scenario in process ([\d.]+)x"),
    "--compose, recording": (["bench/bench_dds.py", "--compose"],
                             r"real-time factor \(ticks only\)\s+([\d.]+)"),
    "three processes, recording": (["bench/bench_dds.py"],
                                   r"real-time factor \(ticks only\)\s+([\d.]+)"),
}


@contextmanager
def worktree(revision: str):
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "baseline"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(path),
                        revision], check=True, capture_output=True)
        try:
            _share_compiled_kernels(revision, path)
            yield path
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(path)], capture_output=True)


def _share_compiled_kernels(revision: str, path: Path) -> None:
    """
    Give the baseline this tree's compiled chart kernels if their source is the same.

    Where it differs, the baseline's own are compiled in its worktree (about a minute).
    """
    changed = subprocess.run(["git", "-C", str(ROOT), "diff", "--quiet", revision, "--",
                              str(KERNEL_SOURCE)]).returncode
    if changed:
        print(f"{revision}: its chart kernels differ from this tree's: compiling them",
              file=sys.stderr, flush=True)
        subprocess.run([sys.executable, "setup.py", "build_ext", "--inplace"],
                       cwd=path / KERNEL_DIR.parent, check=True, capture_output=True)
        return
    for built in (ROOT / KERNEL_DIR).glob("_chart_kernels*.so"):
        shutil.copy2(built, path / KERNEL_DIR)


def measure(tree: Path, own: bool, args: list, pattern: str) -> float:
    env = dict(os.environ)
    if not own:     # the other tree's packages before this tree's editable installs
        env["PYTHONPATH"] = os.pathsep.join(
            str(package.parent) for package in sorted((tree / "ros2_ws" / "src").glob(
                "*/package.xml")))
    done = subprocess.run([sys.executable, *args], cwd=tree, env=env, capture_output=True,
                          text=True, timeout=900)
    match = re.search(pattern, done.stdout)
    if done.returncode != 0 or match is None:
        raise SystemExit(f"{tree}: {' '.join(args)} failed:\n{done.stdout[-1500:]}"
                         f"\n{done.stderr[-1500:]}")
    return float(match.group(1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--baseline", default="49c05df", help="git revision to compare with")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--steps", type=int, default=10, help="steps of bench_walk")
    parser.add_argument("--duration", type=float, default=5.0, help="sim time of bench_dds [s]")
    parser.add_argument("--skip-dds", action="store_true", help="in-process figures only")
    args = parser.parse_args()
    figures = {name: (command + (["--steps", str(args.steps)] if "bench_walk" in command[0]
                                 else ["--duration", str(args.duration)]
                                 if "bench_dds" in command[0] else []), pattern)
               for name, (command, pattern) in FIGURES.items()
               if not (args.skip_dds and "bench_dds" in command[0])}
    results = {name: {"baseline": [], "this": []} for name in figures}
    with worktree(args.baseline) as baseline:
        for round_ in range(args.rounds):
            for name, (command, pattern) in figures.items():
                for label, tree, own in (("baseline", baseline, False), ("this", ROOT, True)):
                    value = measure(tree, own, command, pattern)
                    results[name][label].append(value)
                    print(f"round {round_ + 1}: {name:40s} {label:8s} {value:6.2f}x", flush=True)
    print(f"\nreal-time factors, median of {args.rounds} rounds alternating "
          f"{args.baseline} and this tree")
    print(f"  {'':40s} {args.baseline:>9s} {'this':>9s} {'ratio':>7s}")
    for name, runs in results.items():
        before, after = statistics.median(runs["baseline"]), statistics.median(runs["this"])
        print(f"  {name:40s} {before:9.2f} {after:9.2f} {after / before:7.2f}")


if __name__ == "__main__":
    main()
