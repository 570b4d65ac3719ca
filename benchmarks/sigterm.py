"""How long a pytest session takes to stop after SIGTERM while its planner spins in a pure-Python
loop: from the signal to the process's exit, the report, database and summary written. CI runners
kill a job a few seconds after SIGTERM; the target is 2 s for the campaign to stop.

    python benchmarks/sigterm.py [repeats]
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

TEST = textwrap.dedent(
    """
    from pathlib import Path

    import pytest

    def spinning(scenario):
        if scenario.matrix.sum() > 38:  # most layouts: spin until stopped
            Path("spinning").touch()
            count = 0
            while True:
                count += 1
        return [scenario.start, (scenario.start[0], 0.0), (scenario.goal[0], 0.0), scenario.goal]

    @pytest.mark.drt(budget=1000, iterations=200)
    def test_spinning(drt_scenarios):
        drt_scenarios.check(spinning)
    """
)


def stop_time(where: list[str]) -> float:
    """Seconds from SIGTERM to the exit of a session whose planner spins, with ``where`` options."""
    with tempfile.TemporaryDirectory() as folder:
        directory = Path(folder)
        (directory / "test_spinning.py").write_text(TEST)
        command = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "--drt-report=r.html", *where]
        process = subprocess.Popen(command, cwd=directory, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        while not (directory / "spinning").exists():
            time.sleep(0.02)
        time.sleep(0.2)  # well inside the loop
        started = time.perf_counter()
        process.terminate()
        process.wait(60)
        elapsed = time.perf_counter() - started
        assert (directory / "r.html").exists(), "the report was not written"
        return elapsed


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    for name, where in (
        ("in process", []),
        ("--drt-isolate", ["--drt-isolate"]),
        ("--drt-workers=2", ["--drt-workers=2"]),
    ):
        times = sorted(stop_time(where) for _ in range(repeats))
        print(
            f"{name:16} SIGTERM to exit, report written: best {times[0]:.2f} s, median {times[len(times) // 2]:.2f} s"
        )


if __name__ == "__main__":
    main()
