"""Suite-wide settings: no test may depend on how fast the machine is.

Hypothesis's default deadline (200 ms per example) fails property tests on a
loaded 2-core machine; a test's correctness never depends on its speed here.
"""

import pytest
from hypothesis import settings

settings.register_profile("lpvtool", deadline=None)
settings.load_profile("lpvtool")


@pytest.fixture(autouse=True, scope="session")
def _private_config_home(tmp_path_factory: pytest.TempPathFactory) -> None:
    """No test writes to the user's ~/.config (the batch cache's signing key lives there)."""
    import os

    os.environ["XDG_CONFIG_HOME"] = str(tmp_path_factory.mktemp("config-home"))
    os.environ.pop("LPVTOOL_CACHE_KEY", None)
