"""Peak resident memory of a command and all its child processes (Linux /proc), sampled.

    python scripts/peak_memory.py [--interval-s 0.05] -- needlers simulate
    python scripts/peak_memory.py -- needlers generate mem --grid 2x1 --workers 2 --out /tmp/mem

Prints the peak of the summed resident set (the command and every descendant alive at one sample:
what the machine must hold at once), the peak of the largest single process, the process count at
the summed peak and the wall time. Sampling can miss a peak shorter than the interval; the kernel's
own high-water mark of the command itself (VmHWM) is printed beside it as a check.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path


def _children() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        # The command name may hold spaces and parentheses: the fields follow the last ')'.
        fields = text[text.rindex(")") + 2 :].split()
        tree.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    return tree


def _status_kib(pid: int, key: str) -> int:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(key + ":"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def _tree(root: int) -> list[int]:
    tree = _children()
    pids, todo = [], [root]
    while todo:
        pid = todo.pop()
        pids.append(pid)
        todo.extend(tree.get(pid, []))
    return pids


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--interval-s", type=float, default=0.05, help="sampling interval (s)")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="the command, after --")
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("give the command to measure after --")
    if not args.interval_s > 0:
        parser.error(f"--interval-s must be > 0, got {args.interval_s}")
    started = time.perf_counter()
    process = subprocess.Popen(command)
    peak_sum = peak_single = peak_count = hwm = 0
    while process.poll() is None:
        pids = _tree(process.pid)
        rss = [_status_kib(pid, "VmRSS") for pid in pids]
        hwm = max(hwm, _status_kib(process.pid, "VmHWM"))
        if sum(rss) > peak_sum:
            peak_sum, peak_count = sum(rss), sum(1 for r in rss if r > 0)
        peak_single = max([peak_single, *rss])
        time.sleep(args.interval_s)
    wall_s = time.perf_counter() - started
    print(
        f"peak summed RSS {peak_sum / 1024:.0f} MiB ({peak_count} processes), "
        f"largest process {peak_single / 1024:.0f} MiB, "
        f"command's own high-water mark {hwm / 1024:.0f} MiB, "
        f"wall {wall_s:.1f} s, exit code {process.returncode}",
        file=sys.stderr,
    )
    return process.returncode


if __name__ == "__main__":
    sys.exit(main())
