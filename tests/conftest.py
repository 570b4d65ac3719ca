# pytester's in-process runs restore sys.modules afterwards, and numpy (and matplotlib's caches)
# cannot be imported twice in one process: import the engine, the report, scipy's special functions
# (the failure rates' intervals) and Hypothesis (whose pytest plugin imports it at the end of every
# run) once, before any inline run.

import hypothesis  # noqa: F401
import matplotlib.backends.backend_svg  # noqa: F401
import pytest
import scipy.special  # noqa: F401
import shapely  # noqa: F401
from helpers import share_planners

import pytest_drt.campaign  # noqa: F401
import pytest_drt.database  # noqa: F401
import pytest_drt.message  # noqa: F401
import pytest_drt.outcome  # noqa: F401
import pytest_drt.report.data  # noqa: F401
import pytest_drt.report.html  # noqa: F401


@pytest.fixture
def shared_planners(pytester):
    """pytester, with tests/planners.py and tests/faulty_planners.py beside the files it writes
    (:func:`helpers.share_planners`)."""
    return share_planners(pytester)
