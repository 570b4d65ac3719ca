"""The verdict kinds: one registry that the oracle, the settings, the messages and the report read.

Pure Python (no numpy), so that settings validation at collection time stays light.
"""

from __future__ import annotations

VERDICT_KINDS = ("crash", "timeout", "error", "no_path", "invalid", "endpoints", "bounds", "collision", "budget", "ok")
"""Every verdict kind, in the order they are checked: how the call ended (``crash``: the planner
took its worker process down, ``timeout``: it ran past ``timeout``, ``error``: it raised), then the
oracle's checks of the answer."""

FAILING_KINDS = VERDICT_KINDS[:-1]
"""Every kind but ``ok``: the kinds ``fail_on`` chooses from (all of them by default)."""

SCORED_KINDS = frozenset({"ok", "budget"})
"""Verdicts whose quality is 1/length; every other verdict has quality 0 (or, when accepted, none)."""
