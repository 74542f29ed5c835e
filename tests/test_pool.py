"""The process pool: results in completion order, and workers that do not outlive a killed parent."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from needlers._pool import as_finished


def _square(x: int) -> int:
    return x * x


def test_every_task_finishes_once_with_two_workers() -> None:
    assert sorted(as_finished(_square, list(range(6)), 2, on_loss="nothing kept")) == [0, 1, 4, 9, 16, 25]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie still answers; it is gone once its state is Z or X.
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the parent-death signal is Linux's")
def test_workers_exit_when_their_parent_is_killed(tmp_path: Path) -> None:
    script = textwrap.dedent(
        f"""
        import os, signal, time
        from pathlib import Path
        from needlers._pool import as_finished

        def task(i):
            Path({str(tmp_path)!r}, f"worker-{{os.getpid()}}").touch()
            time.sleep(0.2 if i == 0 else 60)
            return i

        if __name__ == "__main__":
            for _ in as_finished(task, list(range(4)), 2, on_loss="-"):
                os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    (tmp_path / "parent.py").write_text(script)
    parent = subprocess.run([sys.executable, str(tmp_path / "parent.py")], cwd=tmp_path, timeout=120)
    assert parent.returncode == -signal.SIGKILL
    workers = [int(p.name.split("-")[1]) for p in tmp_path.glob("worker-*")]
    assert workers, "no worker started"
    deadline = time.monotonic() + 20.0
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in workers if _alive(pid)], "workers outlived their killed parent"
