"""Planners and helpers shared by the tests."""


def below(scenario):
    """Along the region's lowest edge: never collides; length 200 on the default region."""
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    ymin = scenario.bounds[1]
    return [(x0, y0), (x0, ymin), (x1, ymin), (x1, y1)]


def straight(scenario):
    return [scenario.start, scenario.goal]


def failure_text(result):
    """The drt failure message out of a pytester run's output."""
    lines = result.stdout.lines
    begin = next(i for i, line in enumerate(lines) if line.startswith(("DRT campaign", "A drt_example", "A saved")))
    end = next(i for i, line in enumerate(lines) if "drt summary" in line or "short test summary" in line)
    return "\n".join(lines[begin:end])
