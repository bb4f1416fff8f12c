"""Settings for the whole test suite.

Property-based tests (hypothesis) draw their examples from a fixed seed when ``CI`` is
set, as `.ci/run` sets it, so a CI run is reproducible; elsewhere they draw new examples
on every run (and replay the failures they found from hypothesis' example database).
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None)
settings.load_profile("ci" if os.environ.get("CI") else "default")
