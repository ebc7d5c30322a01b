"""``discretize:`` bad input: one located message, exit 2, no traceback (issue 20).

Ts ≤ 0 or not a number, an unknown method, out-of-range degree or cells, a remainder too
large to certify (the message says so and suggests cells or a smaller Ts), and
``discretize`` on a plant that ``time:`` declares discrete (checked in one place,
:func:`lpvtool.spec.discretize.check_discretize_domain`).
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from cli_helpers import BASE, assert_bad_input, run, strict_json, where

from lpvtool.errors import SpecError
from lpvtool.spec.discretize import check_discretize_domain
from lpvtool.spec.load import parse_spec


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "plant.yaml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("entry", "needle", "key"),
    [
        ("{sample_time: 0}", "sample time Ts > 0", "discretize.sample_time"),
        ("{sample_time: -1e-3}", "sample time Ts > 0", "discretize.sample_time"),
        ("{sample_time: abc}", "discretize.sample_time", "discretize.sample_time"),
        ("{sample_time: 0.01, method: foh}", "zoh", "discretize.method"),
        ("{sample_time: 0.01, degree: 0}", "integer from 1 to 8", "discretize.degree"),
        ("{sample_time: 0.01, cells: 1.5}", "integer from 1 to 256", "discretize.cells"),
        ("{method: zoh}", "sample_time", "discretize"),
        ("{sample_time: 0.01, max_remainder: 0}", "remainder limit > 0", "discretize"),
    ],
)
def test_bad_discretize_is_a_located_error(
    tmp_path: Path, entry: str, needle: str, key: str
) -> None:
    text = BASE + f"discretize: {entry}\n"
    path = _write(tmp_path, text)
    message = assert_bad_input(run("check", path), needle, key)
    line, _ = where(text, "discretize:")
    assert f"plant.yaml:{line}:" in message


def test_a_remainder_too_large_to_certify_says_so_and_what_to_try(tmp_path: Path) -> None:
    text = BASE + "discretize: {sample_time: 2, degree: 1, cells: 1}\n"
    path = _write(tmp_path, text)
    line, column = where(text, "2", after="sample_time:")
    assert_bad_input(
        run("check", path),
        f"plant.yaml:{line}:{column}: discretize.sample_time",
        "too large to certify",
        "more cells",
        "smaller sample_time",
    )


def test_the_spec_records_the_options() -> None:
    spec = parse_spec(BASE + "discretize: {sample_time: 0.01, degree: 3, cells: 4}\n")
    assert spec.discretize is not None
    assert (spec.discretize.sample_time, spec.discretize.method) == (0.01, "zoh")
    assert (spec.discretize.degree, spec.discretize.cells) == (3, 4)
    assert parse_spec(BASE).discretize is None


class _Reader:
    """The loader reader's ``error``, for the domain check on its own."""

    def error(self, message: str, path: str, node: yaml.Node) -> SpecError:
        line, column = node.start_mark.line + 1, node.start_mark.column + 1
        return SpecError(message, file="plant.yaml", path=path, line=line, column=column)


def test_discretize_on_a_declared_discrete_plant_is_refused() -> None:
    root = yaml.compose(
        "time: {domain: discrete, sample_time: 0.01}\ndiscretize: {sample_time: 0.01}\n"
    )
    nodes = {k.value: v for k, v in root.value}
    with pytest.raises(SpecError, match="discrete already") as info:
        check_discretize_domain(_Reader(), nodes["discretize"], nodes["time"])
    assert info.value.path == "discretize" and info.value.line == 2


def test_a_continuous_time_key_is_accepted() -> None:
    root = yaml.compose("time: {domain: continuous}\ndiscretize: {sample_time: 0.01}\n")
    nodes = {k.value: v for k, v in root.value}
    check_discretize_domain(_Reader(), nodes["discretize"], nodes["time"])
    check_discretize_domain(_Reader(), nodes["discretize"], None)


def test_the_prepared_model_is_the_discrete_one(tmp_path: Path) -> None:
    from lpvtool.pipeline.run import prepare

    spec = parse_spec(BASE + "discretize: {sample_time: 0.01, degree: 2}\n")
    prepared = prepare(spec, "plant.yaml")
    assert prepared.discretisation is not None
    model = prepared.model
    assert model.domain.sample_time == 0.01 and model.remainder is not None
    assert model.remainder.as_dict()["method"] == "zoh"
    assert model.remainder.as_dict()["degree"] == {"theta": 2}


def test_the_report_records_the_discretisation(tmp_path: Path) -> None:
    text = BASE + "discretize: {sample_time: 0.01, degree: 2, cells: 2}\n"
    result = run("vertices", _write(tmp_path, text), "--json")
    assert result.exit_code == 0, result.output
    record = strict_json(result.stdout)["remainder"]
    assert (record["method"], record["sample_time"], record["cells"]) == ("zoh", 0.01, 2)
    assert record["degree"] == {"theta": 2}
    assert set(record["max_entry"]) == {"A", "B", "Bw"}
    assert 0 < record["cell_max_entry"]["A"] <= record["max_entry"]["A"]
