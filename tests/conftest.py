"""Session-wide: the compiled-tracker cache lives in a temporary directory.

Every ``rti-c`` tracker built in a test session (and in worker processes it starts, through
the environment) shares one cache, so the generated C is compiled once per session and the
user's own cache is never touched.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from tracker.codegen import CACHE_ENV


@pytest.fixture(scope="session", autouse=True)
def compiled_tracker_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """The session's cache directory for compiled trackers."""
    before = os.environ.get(CACHE_ENV)
    path = str(tmp_path_factory.mktemp("semipark-cache"))
    os.environ[CACHE_ENV] = path
    yield path
    if before is None:
        os.environ.pop(CACHE_ENV, None)
    else:
        os.environ[CACHE_ENV] = before
