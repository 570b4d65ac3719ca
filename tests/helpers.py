"""Helpers shared by the tests (the planners they share are in planners.py)."""

from pathlib import Path

SHARED = ("planners.py", "faulty_planners.py")
"""The planner modules of tests/ that the test files pytester writes may import."""


def share_planners(pytester):
    """Copy tests/planners.py and tests/faulty_planners.py beside the test files pytester writes,
    so that those files can ``from planners import below`` (and ``from faulty_planners import
    exits_0``) in in-process runs, subprocess runs, pytest-xdist workers and isolated workers."""
    here = Path(__file__).parent
    for name in SHARED:
        (pytester.path / name).write_text((here / name).read_text())
    return pytester


def failure_text(result):
    """The drt failure message out of a pytester run's output."""
    lines = result.stdout.lines
    begin = next(i for i, line in enumerate(lines) if line.startswith(("DRT campaign", "A drt_example", "A saved")))
    end = next(i for i, line in enumerate(lines) if "drt summary" in line or "short test summary" in line)
    return "\n".join(lines[begin:end])


def counted_source(planner):
    """Test-module source defining ``counted``, ``planner`` with every call's seed kept, and a
    teardown that prints how many calls the module made (read by :func:`planner_calls`, run -s)."""
    return f"""
CALLS = []


def counted(scenario):
    CALLS.append(scenario.seed)
    return {planner}(scenario)


def teardown_module():
    print("\\nPLANNER CALLS", len(CALLS))
"""


def planner_calls(result):
    """The planner calls a module made with :func:`counted_source`'s ``counted``."""
    return int(next(line for line in result.stdout.lines if line.startswith("PLANNER CALLS")).split()[-1])
