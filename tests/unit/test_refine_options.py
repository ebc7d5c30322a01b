"""``analysis.tolerance`` (issue 19): read from the spec, located when wrong, overridden
by ``check --tolerance``, and used by the rate-bounded tests too."""

import pytest

from lpvtool.errors import SpecError
from lpvtool.pipeline.run import _tolerance, check_options, prepare
from lpvtool.spec import parse_spec


def _spec_text(value):
    text = open("specs/buck.yaml").read()
    return text.replace("analysis:\n", f"analysis:\n  tolerance: {value}\n", 1)


def test_the_spec_sets_the_tolerance_and_the_flag_overrides_it(tmp_path):
    path = tmp_path / "b.yaml"
    path.write_text(_spec_text("0.05"))
    prepared = prepare(parse_spec(path.read_text(), file=str(path)), str(path))
    assert prepared.spec.analysis.tolerance == 0.05
    assert check_options(prepared).refine.tolerance == 0.05
    assert check_options(prepared, refine_tolerance=0.01).refine.tolerance == 0.01
    assert _tolerance(None, None) == 0.02


@pytest.mark.parametrize("value", ["-0.1", "[1]"])
def test_a_bad_tolerance_is_one_located_message(value):
    with pytest.raises(SpecError) as err:
        parse_spec(_spec_text(value), file="b.yaml")
    assert "analysis.tolerance" in str(err.value) and "b.yaml:" in str(err.value)
