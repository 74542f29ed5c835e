"""Run the closed-loop insertion benchmark of two commits alternately, in one session, and compare them.

Usage: ``python scripts/bench_against.py REV [--rounds 3] [--scenes default]``. Builds the ``insertion``
bench (release) of ``REV`` in a temporary git worktree and of the working tree, runs them in turn
``--rounds`` times each (alternating, so that both see the same machine load), and prints the median,
q75 and mean of the total step time per solver with the same-run ratio. The bench's own output is
in ``target/bench-against/``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def build(source: Path, target_dir: Path) -> Path:
    """Builds the insertion bench of the checkout at ``source``; returns its executable."""
    env = {**os.environ, "CARGO_TARGET_DIR": str(target_dir)}
    command = ["cargo", "bench", "-p", "needlers-core", "--bench", "insertion", "--no-run"]
    out = subprocess.run(
        [*command, "--message-format=json"],
        cwd=source,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    )
    for line in out.stdout.splitlines():
        message = json.loads(line)
        artifact = message.get("reason") == "compiler-artifact" and message["target"]["name"] == "insertion"
        if artifact and message.get("executable"):
            return Path(message["executable"])
    sys.exit(f"no insertion bench executable built in {source}")


def run(executable: Path, scenes: str, out: Path) -> list[dict[str, object]]:
    env = {**os.environ, "NEEDLERS_BENCH_SCENES": scenes, "NEEDLERS_BENCH_JSON": str(out)}
    subprocess.run([str(executable)], env=env, check=True, stdout=subprocess.DEVNULL)
    result: list[dict[str, object]] = json.loads(out.read_text())
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", help="reference commit")
    parser.add_argument("--rounds", type=int, default=3, help="runs of each build, alternating")
    parser.add_argument("--scenes", default="default", help="NEEDLERS_BENCH_SCENES: default, fine or both")
    parser.add_argument(
        "--ref-target", type=Path, default=None, help="cargo target folder of the reference build (kept)"
    )
    args = parser.parse_args()
    if args.rounds < 1:
        sys.exit(f"--rounds must be >= 1, got {args.rounds}")
    work = ROOT / "target" / "bench-against"
    work.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="needlers-bench-") as tmp:
        tree = Path(tmp) / "ref"
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), args.rev], cwd=ROOT, check=True)
        try:
            builds = {
                args.rev: build(tree, args.ref_target or work / "target-ref"),
                "working tree": build(ROOT, ROOT / "target"),
            }
            samples: dict[tuple[str, str, str], list[dict[str, float]]] = {}
            for k in range(args.rounds):
                for label, exe in builds.items():
                    out = work / f"{label.replace(' ', '-')}-{k}.json"
                    for case in run(exe, args.scenes, out):
                        key = (label, str(case["case"]), str(case["solver"]))
                        stages = case["stages_ms"]
                        assert isinstance(stages, dict)
                        samples.setdefault(key, []).append(stages["total"])
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, check=False)
    print(f"{'build':<14} {'case':<32} {'solver':<22} {'median ms':>10} {'q75 ms':>8} {'mean ms':>8}")
    means: dict[tuple[str, str], dict[str, float]] = {}
    for (label, case, solver), runs in samples.items():
        median = statistics.median(r["median"] for r in runs)
        q75 = statistics.median(r["q75"] for r in runs)
        mean = statistics.mean(r["mean"] for r in runs)
        means.setdefault((case, solver), {})[label] = mean
        print(f"{label:<14} {case:<32} {solver:<22} {median:>10.3f} {q75:>8.3f} {mean:>8.3f}")
    for (case, solver), by_build in means.items():
        if len(by_build) == 2:
            ref, new = by_build[args.rev], by_build["working tree"]
            print(f"{case}, {solver}: working tree / {args.rev} mean step = {new / ref:.2f}")


if __name__ == "__main__":
    main()
