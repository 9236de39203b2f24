"""Hypothesis profiles for the hardening tests.

``ci`` (loaded when the ``CI`` environment variable is set): derandomised, so every run draws
the same examples; a bounded number of examples; no deadline (solver times vary with machine
load, and no test here asserts on time); ``print_blob`` so a failure prints the line that
reproduces it. ``dev`` (otherwise): the same, with somewhat more examples.

Each property asks for its own number of examples through :func:`scaled` (many for the fast
G1 planner, a handful for G2 plans and closed-loop runs), scaled the same way.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

_COMMON = {
    "derandomize": True,
    "deadline": None,
    "print_blob": True,
    "database": None,
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
}
settings.register_profile("ci", max_examples=12, **_COMMON)
settings.register_profile("dev", max_examples=20, **_COMMON)
PROFILE = "ci" if os.environ.get("CI") else "dev"
settings.load_profile(PROFILE)


def scaled(n_ci: int) -> settings:
    """Settings with ``n_ci`` examples under ``ci`` and about half as many again in dev."""
    return settings(max_examples=n_ci if PROFILE == "ci" else n_ci + max(1, n_ci // 2))
