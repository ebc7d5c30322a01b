"""LPV control 3 (eqs. 35–36): check certifies the ε-augmented closed loop with the same tests."""

import numpy as np
import sympy

from lpvtool.design.augment import augmented_model, augmented_model_vertices
from lpvtool.pipeline.run import check_spec, prepare
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec, parse_spec

MASS_SPRING_TRACKING = (
    open("specs/mass_spring.yaml").read()
    + """
simulations:
  track:
    t_final: 5
    parameters: {theta: "2"}
    controller: tracking3
    reference: {x_d: [1, 0]}
    epsilon: 0.01
"""
)


def test_augmented_model_is_eq_35():
    model = build_model(load_spec("specs/mass_spring.yaml"))
    aug = augmented_model(model, 0.01)
    theta = model.symbols[0]
    A = aug.matrices["A"]
    assert A.shape == (4, 4)
    assert A[:2, 2:] == -sympy.eye(2)
    assert A[2:, :2] == sympy.Rational(1, 100) * sympy.eye(2)
    assert A[2:, 2:] == model.matrices["A"]
    assert theta in A.free_symbols
    vert = augmented_model_vertices(model, 0.01)
    np.testing.assert_allclose(aug.at_vertices("A"), vert.A)
    np.testing.assert_allclose(aug.at_vertices("B"), vert.B)


def test_check_reports_the_augmented_tests(tmp_path):
    path = tmp_path / "ms.yaml"
    path.write_text(MASS_SPRING_TRACKING)
    spec = parse_spec(path.read_text(), file=str(path))
    run = check_spec(prepare(spec, str(path)))
    aug = run.report["augmented"]
    assert aug["scenario"] == "track" and aug["epsilon"] == 0.01
    assert aug["counts_toward_verdict"] is False
    names = {t["name"]: t for t in aug["tests"]}
    assert {"closed_loop_qs", "lq_cost", "l2_gain"} <= set(names)
    assert names["closed_loop_qs"]["conditions"] == "vertex"  # B is θ-free here too
    assert len(aug["gains"][0][0]) == 4  # [K_o,i K_i]
    assert run.result.verdict == "certified"  # the main verdict is the regulation design's


def test_the_relaxed_hurwitz_margin_is_an_option():
    import pytest

    from lpvtool.design.augment import AugmentedOptions

    model = build_model(load_spec("specs/buck.yaml"))
    assert AugmentedOptions().hurwitz_rtol == 1e-14
    # The design's Hurwitz margin is min(rtol·‖A_cl‖, atol): the ε-only integrator modes of
    # the buck converter (near −ε/|λ(A_i)|) pass the default, so no vertex needs relaxing.
    assert augmented_model_vertices(model, 1e-3).notes == ()
    with pytest.raises(ValueError, match="hurwitz_rtol"):
        AugmentedOptions(hurwitz_rtol=0.0)
