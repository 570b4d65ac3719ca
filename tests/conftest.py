# pytester's in-process runs restore sys.modules afterwards, and numpy cannot be imported twice in
# one process: import the engine (with numpy and shapely) and Hypothesis, whose pytest plugin
# imports it at the end of every run, once, before any inline run.
import hypothesis  # noqa: F401
import shapely  # noqa: F401

import pytest_drt.campaign  # noqa: F401
import pytest_drt.message  # noqa: F401
