"""Fixtures several test modules share: certificates generated once per test session (the helpers that
build them are cached, in ``helpers.py``); and the tiers: the tests marked ``slow`` are left out of
``make test`` and run by ``make test-slow`` (CI runs both)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import pytest
from helpers import Doc, committed_document, generated_document, made

if TYPE_CHECKING:  # the generators are imported by the fixtures that use them
    from certify.dsl import System
    from certify.generators.base import Generated

    Made = tuple[System, Generated, Doc]


#: The fixtures that take half a minute or more of CPU to build: every test using one of them is slow.
SLOW_FIXTURES = {
    "demo",  # test_cli.py: `make demo`'s command on every system
    "cluster",  # test_cli_workers.py: a dask LocalCluster
    "runs",  # test_cli_workers.py: the same check with 1 and 2 workers and on the cluster
}

#: The slow tests that build what they need themselves (5 to 90 s of CPU each), by module: a name, or a
#: name with its parameters' id (``name[id]``). Measured with --durations and the CPU of each test.
SLOW_TESTS = {
    "test_clearance_tube.py": {"test_the_arms_committed_tube_is_just_below_the_sampled_clearance",
                               "test_check_verifies_the_arms_tube"},
    "test_cli_expected_failures.py": {"test_an_expected_failure_among_ordinary_systems_is_in_the_index",
                                      "test_an_ordinary_failure_still_fails_beside_expected_ones"},
    "test_cli_output.py": {"test_reproduce_for_real_ends_with_its_counts"},
    "test_cli_workers.py": {"test_an_expected_failure_that_fails_and_one_that_does_not_exit_alike",
                            "test_a_task_that_cannot_write_is_one_line",
                            "test_a_bad_dask_address_is_one_line_and_exit_2",  # dask's connect timeouts
                            "test_dask_workers_with_threads_are_refused_before_any_work"},
    "test_composite.py": {"test_error_with_two_roots_in_the_z_range_is_not_certified"},
    "test_composite_tight.py": {"test_arm_levels_are_at_least_0_8_of_the_sampled_best",
                                "test_arm_beta1_and_gamma_are_sound_and_within_2_5_of_their_sampled_best",
                                "test_arm_level_one_percent_above_and_beta1_one_percent_below_are_not_verified"},
    "test_host.py": {"test_both_systems_verify_with_the_obligations_in_order[host_r2]"},
    "test_host_tight.py": {"test_host_r2_c_and_d_one_percent_up_are_not_verified",
                           "test_host_r2_delta_star_one_percent_up_is_not_verified"},
    "test_kernel_adversarial.py": {"test_mutation_fuzz_of_the_proofs"},
    "test_kernel_host.py": {"test_r2_z_sphere_bounds_below_the_value_at_a_point_are_rejected",
                            "test_the_committed_host_proofs_verify",
                            "test_r2_a_rate_of_xi_changed_on_z_equal_0_only_verifies",
                            "test_r2_u0_written_with_sign_times_square_on_the_faces_verifies",
                            "test_r2_a_rate_that_differs_where_both_z_are_0_is_rejected_at_structure",
                            "test_r2_a_rate_of_xi_that_vanishes_on_z2_equal_0_is_rejected_at_structure"},
    "test_kernel_linearization.py": {
        "test_crane_after_the_extension_has_relative_degree_4_4_4_and_the_closed_form_determinant"},
    "test_kernel_statements.py": {f"{name}[{system}]" for system in ("arm_ik", "host_r2") for name in (
        "test_every_proof_has_a_statement_and_resists_renaming",
        "test_statements_over_models_with_poles_say_where_they_hold",
        "test_every_conclusion_is_a_shortening_of_its_statement")},
    "test_mutation_corpus.py": {f"test_no_mutant_the_float_judge_calls_false_verifies[{system}]"
                                for system in ("arm_ik", "host_r2", "crane", "arm_computed_torque")},
    "test_periodic.py": {"test_alpha2_on_the_circle_against_dense_sampling"},
    "test_reproduce.py": {"test_every_claim_gets_a_verdict"},
    "test_reproducible.py": {"test_proofs_do_not_depend_on_the_floating_point_path"},
    "test_readme.py": {"test_reproduce_counts_are_what_reproduce_finds",
                       "test_walkthrough_commands_print_what_the_readme_shows"},
    "test_roa_search.py": {"test_on_the_3_state_example_degree_4_certifies_no_less_than_degree_2"},
    "test_robustness.py": {"test_the_committed_proofs_verify_against_their_files"},
    "test_simulate_tracking.py": {"test_pipeline_double_check"},
    "test_statements_golden.py": {f"test_words_match_golden_file[{name}]"
                                  for name in ("documents", "clearance_tube", "lyapunov_identity")},
    "test_tracking_scenarios.py": {  # the crane's closed-loop runs (its module fixture, 10 s per worker)
        "test_crane_scenarios_stay_inside_the_certified_bound_and_high_gain_peaks",
        "test_crane_loop_errors_under_the_bound_from_the_proof",
        "test_crane_gravity_mismatch_stays_inside_its_certified_bound"},
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark ``slow`` the tests of :data:`SLOW_TESTS` and those using a fixture of :data:`SLOW_FIXTURES`."""
    for item in items:
        named = SLOW_TESTS.get(item.path.name, set())
        function = getattr(item, "originalname", item.name)
        if item.name in named or function in named or SLOW_FIXTURES.intersection(
                getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def smc_dynamic() -> Made:
    """systems/smc_dynamic.sys, its first-order sliding_mode certificate (16 leaves) and its document."""
    return made("smc_dynamic.sys")


@pytest.fixture(scope="session")
def sta() -> Made:
    """systems/sta.sys, its super-twisting sliding_mode certificate (16 leaves) and its document."""
    return made("sta.sys")


@pytest.fixture(scope="session")
def host_r1_perturbed() -> Made:
    """systems/host_r1_perturbed.sys and its super-twisting sliding_mode certificate; 7 cuts: tight enough
    for the gain scale μ = 1/2 (kP = kI = 2)."""
    return made("host_r1_perturbed.sys", 7)


@pytest.fixture(scope="session")
def host_r1() -> Doc:
    """The document of the host certificate of systems/host_r1.sys."""
    return generated_document("host_r1")


@pytest.fixture(scope="session")
def host_r2() -> Doc:
    """The document of the host certificate of systems/host_r2.sys, from its committed proof (generating it
    takes a minute and a half of CPU; :func:`helpers.committed_document` says why the proof may stand in)."""
    return committed_document("host_r2")
