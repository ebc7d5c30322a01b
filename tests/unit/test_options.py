"""Options and model data validate themselves on construction (issue 8, item 7)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy

from lpvtool.analysis import CheckOptions
from lpvtool.batch import BatchOptions
from lpvtool.cli.options import SDP_SOLVERS_HELP, sdp_solvers
from lpvtool.errors import SDP_SOLVERS, ModelError, UsageError
from lpvtool.lmi import SolverOptions
from lpvtool.plant.model import LPVModel
from lpvtool.plant.polytope import Polytope


@pytest.mark.parametrize("solver", ["nosuch", SolverOptions(solver="nosuch")])
def test_check_options_refuse_an_unknown_solver_and_name_the_sdp_solvers(solver: object) -> None:
    with pytest.raises(ValueError, match="nosuch") as info:
        CheckOptions(solver=solver)  # type: ignore[arg-type]
    assert all(name in str(info.value) for name in SDP_SOLVERS)


def test_check_options_refuse_a_solver_without_semidefinite_cones() -> None:
    with pytest.raises(ValueError, match="semidefinite cones.*'osqp'"):
        CheckOptions(solver=SolverOptions(solver="osqp"))


@pytest.mark.parametrize("name", SDP_SOLVERS)
def test_check_options_take_every_sdp_solver(name: str) -> None:
    assert CheckOptions(solver=SolverOptions(solver=name)).solver.solver == name


@pytest.mark.parametrize(
    ("fields", "needle"),
    [
        ({"gamma": 0.0}, "gamma"),
        ({"gamma": float("inf")}, "gamma"),
        ({"grid": 1}, "grid"),
        ({"grid": -1}, "grid"),
        ({"grid": True}, "grid"),
        ({"hinf_rtol": 1.0}, "hinf_rtol"),
        ({"conditions": "nosuch"}, "conditions"),
        ({"Pi": np.ones((2, 3))}, "Pi"),
        ({"Pi": np.array([[np.nan]])}, "Pi"),
    ],
)
def test_check_options_refuse_bad_values(fields: dict[str, object], needle: str) -> None:
    with pytest.raises(ValueError, match=f"CheckOptions.{needle}"):
        CheckOptions(**fields)  # type: ignore[arg-type]


def test_check_options_keep_a_read_only_copy_of_pi() -> None:
    Pi = np.eye(2)
    options = CheckOptions(Pi=Pi)
    assert options.Pi is not None and not options.Pi.flags.writeable
    Pi[0, 0] = 5.0
    assert options.Pi[0, 0] == 1.0


def test_batch_options_refuse_an_unknown_solver() -> None:
    with pytest.raises(UsageError, match="nosuch") as info:
        BatchOptions(solver="nosuch")
    assert info.value.option == "solver"
    assert BatchOptions(solver="cvxopt").solver == "cvxopt"


def test_the_help_and_the_installed_solvers_follow_the_one_list() -> None:
    assert SDP_SOLVERS[0] == "clarabel" and "clarabel (default)" in SDP_SOLVERS_HELP
    assert all(name in SDP_SOLVERS_HELP for name in SDP_SOLVERS)
    assert set(sdp_solvers()) <= set(SDP_SOLVERS)


@pytest.mark.parametrize(
    ("names", "lower", "upper", "needle"),
    [
        (("a", "a"), [0, 0], [1, 1], "distinct parameter names"),
        (("a", ""), [0, 0], [1, 1], "distinct parameter names"),
        (("a", "b"), [0], [1, 1], "2 lower and upper bounds"),
        (("a",), [1], [1], "min < max"),
        (("a",), [2], [1], "min < max"),
        (("a",), [0], [np.inf], "finite bounds"),
        (("a",), [np.nan], [1], "finite bounds"),
    ],
)
def test_polytope_validates_on_construction(
    names: tuple[str, ...], lower: list[float], upper: list[float], needle: str
) -> None:
    with pytest.raises(ModelError, match=needle):
        Polytope(names, np.array(lower, dtype=float), np.array(upper, dtype=float))


def test_polytope_keeps_read_only_copies_of_its_bounds() -> None:
    lower = np.array([0.0, 1.0])
    box = Polytope(("a", "b"), lower, np.array([1.0, 2.0]))
    assert not box.lower.flags.writeable and not box.upper.flags.writeable
    lower[0] = -5.0
    assert box.lower[0] == 0.0


def _model(**changes: object) -> LPVModel:
    th = sympy.Symbol("th", real=True)
    matrices = {
        "A": sympy.ImmutableMatrix([[th, 1], [0, -1]]),
        "B": sympy.ImmutableMatrix([[0], [1]]),
        "C": sympy.ImmutableMatrix([[1, 0]]),
        "D": sympy.ImmutableMatrix([[0]]),
        "Bw": sympy.ImmutableMatrix([[0], [1]]),
        "Dw": sympy.ImmutableMatrix([[0]]),
    }
    fields: dict[str, object] = {
        "name": "m",
        "polytope": Polytope(("th",), np.array([-1.0]), np.array([1.0])),
        "symbols": (th,),
        "matrices": matrices,
        "states": ("x1", "x2"),
        "inputs": ("u",),
        "outputs": ("y",),
        "disturbances": ("w",),
    }
    fields.update(changes)
    return LPVModel(**fields)  # type: ignore[arg-type]


def test_lpv_model_validates_on_construction() -> None:
    model = _model()
    assert model.parameter_names == ("th",)
    with pytest.raises(ModelError, match="one symbol per parameter"):
        _model(symbols=())
    with pytest.raises(ModelError, match="missing matrices Dw"):
        _model(matrices={k: v for k, v in model.matrices.items() if k != "Dw"})
    wrong_b = {**model.matrices, "B": sympy.ImmutableMatrix([[0, 1], [1, 0]])}
    with pytest.raises(ModelError, match=r"expected B of shape \(2, 1\).*found \(2, 2\)"):
        _model(matrices=wrong_b)
    with pytest.raises(ModelError, match=r"expected C of shape \(2, 2\).*found \(1, 2\)"):
        _model(outputs=("y1", "y2"))
