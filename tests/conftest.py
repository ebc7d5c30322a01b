"""Suite-wide settings: no test may depend on how fast the machine is.

Hypothesis's default deadline (200 ms per example) fails property tests on a
loaded 2-core machine; a test's correctness never depends on its speed here. The
examples are drawn from a fixed seed per test (``derandomize``), so a CI run tests
exactly what the last local run tested: a property that fails does so every time, and
a new edge case is found by widening a strategy or adding an ``@example``, not by luck.
Set ``HYPOTHESIS_PROFILE=explore`` to draw fresh examples locally.
"""

import os

import pytest
from hypothesis import settings

settings.register_profile("lpvtool", deadline=None, derandomize=True, database=None)
settings.register_profile("explore", deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "lpvtool"))


@pytest.fixture(autouse=True, scope="session")
def _private_config_home(tmp_path_factory: pytest.TempPathFactory) -> None:
    """No test writes to the user's ~/.config (the batch cache's signing key lives there)."""
    import os

    os.environ["XDG_CONFIG_HOME"] = str(tmp_path_factory.mktemp("config-home"))
    os.environ.pop("LPVTOOL_CACHE_KEY", None)
