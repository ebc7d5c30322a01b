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

#: Left out of ``make test-fast`` (marked ``slow``): a file (``kind/test_x.py``), a test
#: (``kind/test_x.py::test_name``, every parametrisation) or one case of it
#: (``kind/test_x.py::test_name[id]``). Chosen from ``pytest --durations`` runs on a
#: loaded machine: each costs more than about 2.5 s (all its cases together), where most
#: tests cost milliseconds, or shares a module fixture that does (a batch over specs/,
#: a real buck run in a subprocess). Peers, scale and soundness are left out by their
#: folder. A name here that no test has is warned about.
SLOW: frozenset[str] = frozenset(
    {
        "cli/test_batch.py",
        # the whole discretised buck check at the default cover, twice (about 10 s of CPU each)
        "unit/test_delta_form.py::test_the_buck_with_the_default_cover_is_quadratically_stable",
        # check on the buck (about 10 s of CPU), then simulate against its report
        "cli/test_disturbance_cli.py::test_check_then_simulate_against_its_report",
        "unit/test_witness.py::test_a_rate_bounded_witness_is_replayed_along_its_ramps",
        "unit/test_discretize.py::test_the_buck_at_its_sample_times_has_a_small_cell_remainder",
        # 100 stiff buck simulations (issue 21's target): about 30 s of CPU
        "unit/test_actuator.py::test_buck_tracking_boundary_starts_never_saturate",
        "unit/test_dt_integrate.py::test_the_discretised_buck_is_certified_quadratically_stable",
        "unit/test_dt_integrate.py::test_the_discretised_buck_frozen_peak_is_within_1_percent_of_the_continuous",
        "cli/test_runtime_imports.py",
        "cli/test_spec_budget.py::test_the_memory_limit_can_be_raised_and_n40_is_within_the_defaults",
        "property/test_refine.py::test_buck_default_is_refined_to_the_target",
        "property/test_refine.py::test_a_requested_gamma_is_a_target",
        "unit/test_refine_choice.py::test_the_buck_path_bisects_towards_e_zero_and_is_verified",
        "property/test_refine_cover.py::test_the_sqrt_covering_is_refined_to_within_5_percent_of_the_floor",
        "cli/test_batch_review.py::test_the_junit_file_has_no_python_none",
        "cli/test_cli_conventions.py::test_batch_writes_its_summary_with_output_and_keeps_json_file_hidden",
        "cli/test_docs_examples.py::test_example_runs",
        "cli/test_export.py",
        "cli/test_baseline.py::test_batch_records_compares_and_fails_in_junit",
        "cli/test_baseline.py::test_check_fails_on_a_regression",
        "cli/test_baseline.py::test_check_refuses_a_stale_or_missing_baseline",
        "cli/test_cli.py::test_check_buck_gamma_500_certified",
        "cli/test_cli.py::test_check_buck_l2_gain_not_certifiable_at_paper_gamma",
        "cli/test_cli.py::test_check_buck_subprocess_exit_and_clean_stdout",
        "cli/test_cli.py::test_check_cvxopt_subprocess",
        "cli/test_cli.py::test_check_output_file_equals_stdout",
        "cli/test_cli.py::test_error_message_is_one_line",
        "cli/test_cli.py::test_hostile_expression_subprocess",
        "cli/test_cli.py::test_human_output_renders",
        "cli/test_cli.py::test_infeasible_conditions_exit_3_and_a_refutation_exits_1",
        "cli/test_human_output.py::test_batch_json_is_on_stdout_and_json_file_writes_it",
        "cli/test_human_output.py::test_batch_output_fits_and_shows_full_paths_and_locations",
        "cli/test_human_output.py::test_broken_pipe_exits_quietly",
        "cli/test_human_output.py::test_buck_check_summary_is_short_and_ends_with_the_numbers",
        "cli/test_human_output.py::test_check_default_is_a_summary_and_verbose_adds_the_detail",
        "cli/test_human_output.py::test_check_output_of_every_spec_fits",
        "cli/test_human_output.py::test_config_excludes_apply_to_batch",
        "cli/test_human_output.py::test_config_sets_defaults_and_flags_win",
        "cli/test_human_output.py::test_design_vertices_cover_output_fits",
        "cli/test_human_output.py::test_marks_mean_pass_or_fail",
        "cli/test_human_output.py::test_simulate_output_fits",
        "cli/test_human_output.py::test_start_up_does_not_import_the_heavy_packages",
        "cli/test_human_output.py::test_the_verdict_line_of_every_spec_is_one_line",
        "cli/test_human_output.py::test_verbose_has_the_detail_and_quiet_only_the_verdict",
        "cli/test_simulate_output.py::test_a_stop_near_the_end_is_annotated_inside_the_axes",
        "cli/test_simulate_output.py::test_cli_overlay_zoom_and_time_options",
        "cli/test_simulate_output.py::test_estimated_lpv_control_1_is_warned_with_the_reason",
        "cli/test_simulate_output.py::test_overlay_groups_lpv_controls_1_2_and_the_proposed_one",
        "cli/test_startup.py",
        "golden/test_shipped_reports.py::test_report_matches_golden[buck.check]",
        "golden/test_shipped_reports.py::test_report_matches_golden[buck.simulate]",
        "golden/test_shipped_reports.py::test_report_matches_golden[buck_synth.check]",
        "golden/test_shipped_reports.py::test_report_matches_golden[buck_synth.design]",
        "property/test_bernstein.py::test_any_pairwise_certificate_certifies_bernstein",
        "property/test_bernstein.py::test_buck_bernstein_target_is_proven_with_elevation",
        "property/test_bernstein.py::test_cli_conditions_and_elevate",
        "property/test_bernstein.py::test_closed_loop_bernstein_evaluates_to_the_true_closed_loop",
        "property/test_bernstein.py::test_elevation_is_monotone_on_random_plants",
        "property/test_bernstein.py::test_interval_coefficients_enclose_the_exact_ones",
        "property/test_bernstein.py::test_peer_cvxpy_gives_the_same_bernstein_gamma_on_buck",
        "property/test_bernstein.py::test_tanaka_coefficients_are_means_of_the_pairs",
        "property/test_hostile_specs.py::test_heavy_cases_stay_within_a_memory_bound",
        "property/test_hostile_specs.py::test_hostile_specs_give_a_located_error_or_a_result",
        "property/test_inertia.py::test_hurwitz_matrices_are_never_proven_unstable",
        "property/test_interval64.py::test_interval_product_encloses_the_exact_product_of_members",
        "property/test_interval64.py::test_proven_positive_definite_is_exactly_positive_definite",
        "property/test_interval64.py::test_sums_and_differences_enclose",
        "unit/test_architecture.py::test_no_import_circle",
        "unit/test_architecture.py::test_rule",
        "unit/test_architecture.py::test_size_ratchet",
        "unit/test_cover.py::test_affine_images_share_one_fictitious_parameter",
        "unit/test_cover.py::test_buck_three_ways",
        "unit/test_cover.py::test_buck_three_ways_bernstein_rows",
        "unit/test_cover.py::test_check_cover_on_the_shipped_buck_spec_runs_the_main_job",
        "unit/test_cover.py::test_scheduling_changes_the_interpolation_not_the_vertices",
        "unit/test_design.py::test_lqr_matches_python_control_on_random_systems",
        "unit/test_design.py::test_lqr_seeded_loop_against_python_control",
        "unit/test_expr.py::test_any_text_parses_or_raises_expression_error",
        "unit/test_expr.py::test_arithmetic_is_exact",
        "unit/test_hinf.py::test_random_systems_lower_bound_is_attained_and_beats_a_sweep",
        "unit/test_model.py::test_lambdify_safe_with_every_reserved_name_as_an_argument",
        "unit/test_model.py::test_reserved_names_as_parameter_constant_and_state",
        "unit/test_pdlf.py::test_adaptive_refinement_improves_monotonically",
        "unit/test_pdlf.py::test_buck_bounded_rates_prove_gamma_below_12_and_large_rates_fall_back",
        "unit/test_pdlf.py::test_buck_rate_zero_proves_gamma_below_11",
        "unit/test_pdlf.py::test_certified_pdlf_holds_on_a_dense_grid_of_theta_and_rates",
        "unit/test_pdlf.py::test_check_reports_rate_bounded_rows_that_assume_the_rates",
        "unit/test_pdlf.py::test_frozen_peak_finds_the_buck_peak",
        "unit/test_pdlf.py::test_lyapunov_and_lq_forms_on_buck",
        "unit/test_pdlf.py::test_multiaffine_is_never_worse_than_affine",
        "unit/test_pdlf.py::test_peer_cvxpy_gives_the_same_pdlf_gamma_on_buck",
        "unit/test_pdlf.py::test_rate_tests_run_on_a_covering_with_the_rates_of_its_coordinates",
        "unit/test_pdlf.py::test_rate_zero_is_never_worse_than_common_nor_below_the_frozen_bound",
        "unit/test_pdlf.py::test_simulate_warns_when_theta_breaks_the_declared_rates",
        "unit/test_simulate.py::test_cli_one_scenario_svg_and_bad_usage",
        "unit/test_simulate.py::test_cli_writes_plots_csv_and_json",
        "unit/test_simulate.py::test_example1_closed_loop_is_lti_and_matches_expm",
        "unit/test_spec.py::test_deep_nesting_and_aliases",
        "unit/test_spec.py::test_mutated_specs_raise_only_spec_errors",
        "unit/test_synth.py::test_check_buck_synth_is_certified_and_names_the_synthesis",
        "unit/test_synth.py::test_every_objective_then_check_is_certified",
        "unit/test_synth.py::test_exported_gains_reproduce_the_certificate",
        "unit/test_synth.py::test_gain_bound_holds_on_random_plants",
        "unit/test_synth.py::test_gamma_001_is_reached_with_large_gains",
        "unit/test_synth.py::test_kappa_table_is_reached_and_certified_by_check",
        "unit/test_synth.py::test_kappa_table_matches_cvxpy_peer",
        "unit/test_synth.py::test_maximal_decay_is_the_uncontrollable_mode",
        "unit/test_synth.py::test_never_worse_than_lqr_on_random_plants",
        "unit/test_synth.py::test_random_plants_match_cvxpy_peer",
        "unit/test_synth.py::test_synthesis_on_a_covering_is_checked_on_the_true_plant",
        "unit/test_synth.py::test_synthesis_spec_then_check_is_certified",
    }
)


def _slow_keys(item: pytest.Item) -> tuple[str, ...]:
    """The names an item goes by in :data:`SLOW`: its file, its test, its case."""
    file = item.path.resolve().relative_to(TESTS).as_posix()
    if "::" not in item.nodeid:
        return (file,)
    case = item.nodeid.split("::", 1)[1]
    return file, f"{file}::{case.split('[', 1)[0]}", f"{file}::{case}"


@pytest.hookimpl(tryfirst=True)  # before -m deselects by these markers
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark each test with its folder's kind, and ``slow`` where :data:`SLOW` says so."""
    modules: dict[str, object] = {}
    for item in items:
        keys = _slow_keys(item)
        file = keys[0]
        kind = file.split("/", 1)[0]
        if kind not in KINDS:
            raise pytest.UsageError(
                f"tests/{file}: a test lives in the folder of its kind, one of "
                f"tests/{{{','.join(KINDS)}}}/ (see tests/conftest.py, KINDS)"
            )
        item.add_marker(getattr(pytest.mark, kind))
        modules[file] = getattr(item, "module", None)
        if any(key in SLOW for key in keys):
            item.add_marker(pytest.mark.slow)
    stale = []
    for entry in sorted(SLOW):
        file, _, test = entry.partition("::")
        name = test.split("[", 1)[0]
        gone = not (TESTS / file).is_file()
        if name and file in modules:
            gone = gone or not hasattr(modules[file], name)
        if gone:
            stale.append(entry)
    if stale:
        warnings.warn(
            pytest.PytestWarning(f"tests/conftest.py, SLOW names no test: {stale}"),
            stacklevel=1,
        )
