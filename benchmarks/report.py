"""The size and drawing time of the report of a 200 x 200 test.

    python benchmarks/report.py

Builds the report document of one failed test on a 200 x 200 grid (a campaign of 3 scenarios
whose failure, along the centres of the row of cells just above y = 50, keeps more than 15,000
obstacles after shrink_calls=40, and its random comparison), then renders the HTML page three
times. Prints the time to run the campaigns and build the document, the best and median time to
render the page, its size and its number of images (the docs, reports.md: "a 200 x 200 test draws in under
a second"; tests/report/test_report_page.py checks the page's size and content, not its time).
"""

import statistics
import time

from pytest_drt import falsify
from pytest_drt.campaign import compare_with_random, make_runner
from pytest_drt.outcome import campaign_data
from pytest_drt.report.data import document, report_entry
from pytest_drt.report.html import render

RERUN = "pytest 'test_x.py::test_x' --drt-seed=0"


def through_cells(scenario):
    """Along the centres of the row of cells just above y = 50 (on 200 x 200, y = 50 is a cell border)."""
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    y = y0 + (scenario.bounds[3] - scenario.bounds[1]) / scenario.grid[0] / 2
    return [(x0, y0), (x0, y), (x1, y), (x1, y1)]


def main() -> None:
    started = time.perf_counter()
    main_campaign = falsify(through_cells, 150, iterations=3, grid=(200, 200), shrink_calls=40, confirm=2)
    random = compare_with_random(make_runner(through_cells, main_campaign.settings), main_campaign)
    campaigns = [campaign_data(main_campaign, rerun=RERUN), campaign_data(random, "comparison")]
    doc = document([report_entry("t.py::big", "failed", 1.0, campaigns)], 0, False)
    built = time.perf_counter() - started
    obstacles = len(doc["tests"][0]["campaigns"][0]["failure"]["obstacles"])
    renders = []
    for _ in range(3):
        begin = time.perf_counter()
        page = render(doc)
        renders.append(time.perf_counter() - begin)
    images = page.count("<img ")
    print(f"200 x 200 test, failure with {obstacles} obstacles")
    print(f"  campaigns and report document: {built:6.2f} s")
    print(f"  render the page: best {min(renders):.2f} s, median {statistics.median(renders):.2f} s (3 runs)")
    print(f"  page: {len(page.encode()) / 1e6:.2f} MB, {images} images")


if __name__ == "__main__":
    main()
