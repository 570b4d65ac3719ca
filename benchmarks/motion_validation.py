"""Why the OMPL adapter checks motions exactly: false collisions with OMPL's default validator.

    python benchmarks/motion_validation.py [iterations]

OMPL's default motion validator checks states along a motion at a resolution, so a segment can
clip a circle between two checked states. This runs the same campaigns with the default validator
and with the adapter's exact one, and prints how often the oracle finds a collision.
"""

import math
import sys

from pytest_drt import falsify
from pytest_drt import ompl as drt_ompl


def main() -> None:
    iterations = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    loaded = drt_ompl._ompl()
    exact = loaded["validator"]
    for name in ("RRT", "RRTConnect", "PRM"):
        for label, validator in (
            ("OMPL default", lambda information, scenario: information.getMotionValidator()),
            ("exact", exact),
        ):
            loaded["validator"] = validator
            result = falsify(drt_ompl.planner(name), budget=math.inf, iterations=iterations, explore=True, initial=0.6)
            collisions = result.failure_counts.get("collision", 0)
            print(f"{name:<11} {label:<13} collisions {collisions:4d} / {len(result.history)}")
        loaded["validator"] = exact


if __name__ == "__main__":
    main()
