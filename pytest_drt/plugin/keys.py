"""What the plugin keeps on pytest's stashes: the session's configuration, and per drt test its
settings, its replayed layouts and its campaigns as report data."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from ..executors import DaskSession
    from ..scenario import Example
    from ..settings import Settings
    from .options import DrtConfig

CONFIG_KEY: pytest.StashKey[DrtConfig] = pytest.StashKey()
"""On the config: what the options and the ini file say."""
DASK_KEY: pytest.StashKey[DaskSession] = pytest.StashKey()
"""On the config: the session's Dask client, once a drt test needed it."""
SETTINGS_KEY: pytest.StashKey[Settings] = pytest.StashKey()
"""On a drt test: its validated settings (set at collection)."""
EXAMPLES_KEY: pytest.StashKey[list[Example]] = pytest.StashKey()
"""On a drt test: its drt_example layouts (set at collection)."""
CAMPAIGNS_KEY: pytest.StashKey[list[dict[str, Any]]] = pytest.StashKey()
"""On a drt test: its campaigns as report data, until its call report carries them."""
