"""Suite-wide settings: no test may depend on how fast the machine is.

Hypothesis's default deadline (200 ms per example) fails property tests on a
loaded 2-core machine; a test's correctness never depends on its speed here. The
examples are drawn from a fixed seed per test (``derandomize``), so a CI run tests
exactly what the last local run tested: a property that fails does so every time, and
a new edge case is found by widening a strategy or adding an ``@example``, not by luck.
Set ``HYPOTHESIS_PROFILE=explore`` to draw fresh examples locally.

Tests are laid out by kind, one folder each (see :data:`KINDS`); every test is marked
with its folder's kind, and those :data:`SLOW` names also ``slow``, so that ``-m``
selects them: ``make test-fast`` runs ``(unit or property or golden or cli) and not slow``.
"""

import os
import warnings
from pathlib import Path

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


TESTS = Path(__file__).resolve().parent

#: The kinds of test, one folder of tests/ each; the marker has the folder's name.
KINDS = {
    "unit": "one module or function against closed forms and invariants",
    "property": "hypothesis properties and exact-arithmetic enclosures",
    "golden": "every shipped spec's reports equal the recorded ones",
    "cli": "the command line, its output, files, batch and start-up",
    "peers": "cross-checks against independent implementations (CVXPY, PICOS, CVXOPT)",
    "scale": "costs and limits: what is formed, estimated, cached or refused",
    "soundness": "no false certified, refuted or bound",
}

#: Left out of ``make test-fast``: a file (``kind/test_x.py``) or a test
#: (``kind/test_x.py::test_name``, every parametrisation), taken from one
#: ``pytest --durations=0`` run: each costs seconds where most tests cost milliseconds.
SLOW: frozenset[str] = frozenset()


def _slow_key(item: pytest.Item) -> tuple[str, str]:
    """``(kind/test_x.py, kind/test_x.py::name)`` for an item, without its parameters."""
    file = item.path.resolve().relative_to(TESTS).as_posix()
    name = item.nodeid.split("::", 1)[1].split("[", 1)[0] if "::" in item.nodeid else ""
    return file, f"{file}::{name}"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark each test with its folder's kind, and ``slow`` where :data:`SLOW` says so."""
    used: set[str] = set()
    files: set[str] = set()
    for item in items:
        file, test = _slow_key(item)
        kind = file.split("/", 1)[0]
        if kind not in KINDS:
            raise pytest.UsageError(
                f"tests/{file}: a test lives in the folder of its kind, one of "
                f"tests/{{{','.join(KINDS)}}}/ (see tests/conftest.py, KINDS)"
            )
        item.add_marker(getattr(pytest.mark, kind))
        files.add(file)
        for key in (file, test):
            if key in SLOW:
                item.add_marker(pytest.mark.slow)
                used.add(key)
    stale = sorted(k for k in SLOW - used if k.split("::", 1)[0] in files)
    if stale:
        warnings.warn(
            pytest.PytestWarning(f"tests/conftest.py SLOW names no collected test: {stale}"),
            stacklevel=1,
        )
