"""The IPOPT options a study may set in `solver.options`: an allow-list of numbers and
enumerations, with IPOPT's own ranges and choices (IPOPT 3.14, as bundled with casadi).

Why an allow-list: IPOPT options can name files and libraries (`output_file` creates or truncates
any file, `hsllib` / `pardisolib` load and run a shared library, `option_file_name` reads one), and
a study is input people share: nothing it names may be executed or written (docs/studies.md). Only
options whose values are numbers or fixed keywords are listed; the rest are refused when the study
is validated, with the option's name. Checked here, values in range reach IPOPT unchanged (a yes/no
option also takes YAML's true/false).
"""

from __future__ import annotations

import math
from difflib import get_close_matches

INF = math.inf
REAL, INT = "number", "integer"
YES_NO = ("yes", "no")
INT_MAX = 2**31 - 1  # IPOPT's Index: larger integers wrap around (max_iter: 1e26 ran 0 iterations)

# name -> (REAL | INT, low, low included, high, high included), or a tuple of the allowed words.
# Grouped as IPOPT's documentation groups them. Left out on purpose: output_file, file_print_level,
# file_append, option_file_name, hsllib, pardisolib (files and libraries), print_options_* and
# print_advanced_options (print IPOPT's manual into the log), skip_finalize_solution_call (casadi
# needs the final solution), linear_solver 'custom', and the options of the HSL, Pardiso and SPRAL
# solvers (not in this build; see LINEAR_SOLVERS).
OPTIONS = {
    # Termination
    "tol": (REAL, 0, False, INF, False),
    "s_max": (REAL, 0, False, INF, False),
    "max_iter": (INT, 0, True, INF, False),
    "max_wall_time": (REAL, 0, False, INF, False),
    "max_cpu_time": (REAL, 0, False, INF, False),
    "dual_inf_tol": (REAL, 0, False, INF, False),
    "constr_viol_tol": (REAL, 0, False, INF, False),
    "compl_inf_tol": (REAL, 0, False, INF, False),
    "acceptable_tol": (REAL, 0, False, INF, False),
    "acceptable_iter": (INT, 0, True, INF, False),
    "acceptable_dual_inf_tol": (REAL, 0, False, INF, False),
    "acceptable_constr_viol_tol": (REAL, 0, False, INF, False),
    "acceptable_compl_inf_tol": (REAL, 0, False, INF, False),
    "acceptable_obj_change_tol": (REAL, 0, True, INF, False),
    "diverging_iterates_tol": (REAL, 0, False, INF, False),
    "mu_target": (REAL, 0, True, INF, False),
    # Output
    "print_level": (INT, 0, True, 12, True),
    "print_user_options": YES_NO,
    "print_timing_statistics": YES_NO,
    "print_info_string": YES_NO,
    "inf_pr_output": ('internal', 'original'),
    "print_frequency_iter": (INT, 1, True, INF, False),
    "print_frequency_time": (REAL, 0, True, INF, False),
    # NLP
    "nlp_lower_bound_inf": (REAL, -INF, False, INF, False),
    "nlp_upper_bound_inf": (REAL, -INF, False, INF, False),
    "fixed_variable_treatment": ('make_parameter', 'make_parameter_nodual', 'make_constraint', 'relax_bounds'),
    "dependency_detector": ('none', 'mumps'),
    "dependency_detection_with_rhs": YES_NO,
    "num_linear_variables": (INT, 0, True, INF, False),
    "jacobian_approximation": ('exact', 'finite-difference-values'),
    "gradient_approximation": ('exact', 'finite-difference-values'),
    "findiff_perturbation": (REAL, 0, False, INF, False),
    "kappa_d": (REAL, 0, True, INF, False),
    "bound_relax_factor": (REAL, 0, True, INF, False),
    "honor_original_bounds": YES_NO,
    "check_derivatives_for_naninf": YES_NO,
    "grad_f_constant": YES_NO,
    "jac_c_constant": YES_NO,
    "jac_d_constant": YES_NO,
    "hessian_constant": YES_NO,
    # NLP Scaling
    "nlp_scaling_method": ('none', 'user-scaling', 'gradient-based', 'equilibration-based'),
    "obj_scaling_factor": (REAL, -INF, False, INF, False),
    "nlp_scaling_max_gradient": (REAL, 0, False, INF, False),
    "nlp_scaling_obj_target_gradient": (REAL, 0, True, INF, False),
    "nlp_scaling_constr_target_gradient": (REAL, 0, True, INF, False),
    "nlp_scaling_min_value": (REAL, 0, True, INF, False),
    # Initialization
    "bound_push": (REAL, 0, False, INF, False),
    "bound_frac": (REAL, 0, False, 0.5, True),
    "slack_bound_push": (REAL, 0, False, INF, False),
    "slack_bound_frac": (REAL, 0, False, 0.5, True),
    "constr_mult_init_max": (REAL, 0, True, INF, False),
    "bound_mult_init_val": (REAL, 0, False, INF, False),
    "bound_mult_init_method": ('constant', 'mu-based'),
    "least_square_init_primal": YES_NO,
    "least_square_init_duals": YES_NO,
    # Warm Start
    "warm_start_init_point": YES_NO,
    "warm_start_same_structure": YES_NO,
    "warm_start_bound_push": (REAL, 0, False, INF, False),
    "warm_start_bound_frac": (REAL, 0, False, 0.5, True),
    "warm_start_slack_bound_push": (REAL, 0, False, INF, False),
    "warm_start_slack_bound_frac": (REAL, 0, False, 0.5, True),
    "warm_start_mult_bound_push": (REAL, 0, False, INF, False),
    "warm_start_mult_init_max": (REAL, -INF, False, INF, False),
    "warm_start_entire_iterate": YES_NO,
    "warm_start_target_mu": (REAL, -INF, False, INF, False),
    # Miscellaneous
    "replace_bounds": YES_NO,
    "timing_statistics": YES_NO,
    # Barrier Parameter Update
    "mu_max_fact": (REAL, 0, False, INF, False),
    "mu_max": (REAL, 0, False, INF, False),
    "mu_min": (REAL, 0, False, INF, False),
    "adaptive_mu_globalization": ('kkt-error', 'obj-constr-filter', 'never-monotone-mode'),
    "adaptive_mu_kkterror_red_iters": (INT, 0, True, INF, False),
    "adaptive_mu_kkterror_red_fact": (REAL, 0, False, 1, False),
    "filter_margin_fact": (REAL, 0, False, 1, False),
    "filter_max_margin": (REAL, 0, False, INF, False),
    "adaptive_mu_monotone_init_factor": (REAL, 0, False, INF, False),
    "adaptive_mu_kkt_norm_type": ('1-norm', '2-norm-squared', 'max-norm', '2-norm'),
    "mu_strategy": ('monotone', 'adaptive'),
    "mu_oracle": ('probing', 'loqo', 'quality-function'),
    "fixed_mu_oracle": ('probing', 'loqo', 'quality-function', 'average_compl'),
    "mu_init": (REAL, 0, False, INF, False),
    "barrier_tol_factor": (REAL, 0, False, INF, False),
    "mu_linear_decrease_factor": (REAL, 0, False, 1, False),
    "mu_superlinear_decrease_power": (REAL, 1, False, 2, False),
    "tau_min": (REAL, 0, False, 1, False),
    "sigma_max": (REAL, 0, False, INF, False),
    "sigma_min": (REAL, 0, True, INF, False),
    "quality_function_norm_type": ('1-norm', '2-norm-squared', 'max-norm', '2-norm'),
    "quality_function_centrality": ('none', 'log', 'reciprocal', 'cubed-reciprocal'),
    "quality_function_max_section_steps": (INT, 0, True, INF, False),
    "quality_function_section_sigma_tol": (REAL, 0, True, 1, False),
    "quality_function_section_qf_tol": (REAL, 0, True, 1, False),
    # Line Search
    "line_search_method": ('filter', 'cg-penalty', 'penalty'),
    "alpha_red_factor": (REAL, 0, False, 1, False),
    "accept_every_trial_step": YES_NO,
    "accept_after_max_steps": (INT, -1, True, INF, False),
    "alpha_for_y": ('primal', 'bound-mult', 'min', 'max', 'full', 'min-dual-infeas', 'safer-min-dual-infeas', 'primal-and-full', 'dual-and-full', 'acceptor'),
    "alpha_for_y_tol": (REAL, 0, True, INF, False),
    "tiny_step_tol": (REAL, 0, True, INF, False),
    "tiny_step_y_tol": (REAL, 0, True, INF, False),
    "watchdog_shortened_iter_trigger": (INT, 0, True, INF, False),
    "watchdog_trial_iter_max": (INT, 1, True, INF, False),
    "theta_max_fact": (REAL, 0, False, INF, False),
    "theta_min_fact": (REAL, 0, False, INF, False),
    "eta_phi": (REAL, 0, False, 0.5, False),
    "delta": (REAL, 0, False, INF, False),
    "s_phi": (REAL, 1, False, INF, False),
    "s_theta": (REAL, 1, False, INF, False),
    "gamma_phi": (REAL, 0, False, 1, False),
    "gamma_theta": (REAL, 0, False, 1, False),
    "alpha_min_frac": (REAL, 0, False, 1, False),
    "max_soc": (INT, 0, True, INF, False),
    "kappa_soc": (REAL, 0, False, INF, False),
    "obj_max_inc": (REAL, 1, False, INF, False),
    "max_filter_resets": (INT, 0, True, INF, False),
    "filter_reset_trigger": (INT, 1, True, INF, False),
    "corrector_type": ('none', 'affine', 'primal-dual'),
    "skip_corr_if_neg_curv": YES_NO,
    "skip_corr_in_monotone_mode": YES_NO,
    "corrector_compl_avrg_red_fact": (REAL, 0, False, INF, False),
    "soc_method": (INT, 0, True, 1, True),
    "nu_init": (REAL, 0, False, INF, False),
    "nu_inc": (REAL, 0, False, INF, False),
    "rho": (REAL, 0, False, 1, False),
    "kappa_sigma": (REAL, 0, False, INF, False),
    "recalc_y": YES_NO,
    "recalc_y_feas_tol": (REAL, 0, False, INF, False),
    "slack_move": (REAL, 0, True, INF, False),
    # Linear Solver
    "linear_solver": ('ma27', 'ma57', 'ma77', 'ma86', 'ma97', 'pardiso', 'spral', 'mumps'),
    "linear_system_scaling": ('none', 'mc19', 'slack-based'),
    "linear_scaling_on_demand": YES_NO,
    # Step Calculation
    "mehrotra_algorithm": YES_NO,
    "fast_step_computation": YES_NO,
    "min_refinement_steps": (INT, 0, True, INF, False),
    "max_refinement_steps": (INT, 0, True, INF, False),
    "residual_ratio_max": (REAL, 0, False, INF, False),
    "residual_ratio_singular": (REAL, 0, False, INF, False),
    "residual_improvement_factor": (REAL, 0, False, INF, False),
    "neg_curv_test_tol": (REAL, 0, True, INF, False),
    "neg_curv_test_reg": YES_NO,
    "max_hessian_perturbation": (REAL, 0, False, INF, False),
    "min_hessian_perturbation": (REAL, 0, True, INF, False),
    "perturb_inc_fact_first": (REAL, 1, False, INF, False),
    "perturb_inc_fact": (REAL, 1, False, INF, False),
    "perturb_dec_fact": (REAL, 0, False, 1, False),
    "first_hessian_perturbation": (REAL, 0, False, INF, False),
    "jacobian_regularization_value": (REAL, 0, True, INF, False),
    "jacobian_regularization_exponent": (REAL, 0, True, INF, False),
    "perturb_always_cd": YES_NO,
    # Restoration Phase
    "expect_infeasible_problem": YES_NO,
    "expect_infeasible_problem_ctol": (REAL, 0, True, INF, False),
    "expect_infeasible_problem_ytol": (REAL, 0, False, INF, False),
    "start_with_resto": YES_NO,
    "soft_resto_pderror_reduction_factor": (REAL, 0, True, INF, False),
    "max_soft_resto_iters": (INT, 0, True, INF, False),
    "required_infeasibility_reduction": (REAL, 0, True, 1, False),
    "max_resto_iter": (INT, 0, True, INF, False),
    "resto_penalty_parameter": (REAL, 0, False, INF, False),
    "resto_proximity_weight": (REAL, 0, True, INF, False),
    "bound_mult_reset_threshold": (REAL, 0, True, INF, False),
    "constr_mult_reset_threshold": (REAL, 0, True, INF, False),
    "resto_failure_feasibility_threshold": (REAL, 0, True, INF, False),
    # Hessian Approximation
    "limited_memory_aug_solver": ('sherman-morrison', 'extended'),
    "limited_memory_max_history": (INT, 0, True, INF, False),
    "limited_memory_update_type": ('bfgs', 'sr1'),
    "limited_memory_initialization": ('scalar1', 'scalar2', 'scalar3', 'scalar4', 'constant'),
    "limited_memory_init_val": (REAL, 0, False, INF, False),
    "limited_memory_init_val_max": (REAL, 0, False, INF, False),
    "limited_memory_init_val_min": (REAL, 0, False, INF, False),
    "limited_memory_max_skipping": (INT, 1, True, INF, False),
    "hessian_approximation": ('exact', 'limited-memory'),
    "hessian_approximation_space": ('nonlinear-variables', 'all-variables'),
    # Derivative Checker
    "derivative_test": ('none', 'first-order', 'second-order', 'only-second-order'),
    "derivative_test_first_index": (INT, -2, True, INF, False),
    "derivative_test_perturbation": (REAL, 0, False, INF, False),
    "derivative_test_tol": (REAL, 0, False, INF, False),
    "derivative_test_print_all": YES_NO,
    "point_perturbation_radius": (REAL, 0, True, INF, False),
    # Mumps Linear Solver
    "mumps_print_level": (INT, 0, True, INF, False),
    "mumps_pivtol": (REAL, 0, True, 1, True),
    "mumps_pivtolmax": (REAL, 0, True, 1, True),
    "mumps_mem_percent": (INT, 0, True, INF, False),
    "mumps_permuting_scaling": (INT, 0, True, 7, True),
    "mumps_pivot_order": (INT, 0, True, 7, True),
    "mumps_scaling": (INT, -2, True, 77, True),
    "mumps_dep_tol": (REAL, -INF, False, INF, False),
}

# IPOPT's linear solvers that need no library named by the study: MUMPS and SPRAL are built in;
# the HSL solvers (ma27...ma97) and Pardiso are loaded by IPOPT at run time from its default
# library name (libhsl.so, libpardiso.so) when installed, and reported as unavailable otherwise.
LINEAR_SOLVERS = ("mumps", "spral", "ma27", "ma57", "ma77", "ma86", "ma97", "pardiso")
BUILT_IN_SOLVERS = ("mumps", "spral")
REFUSED = {"output_file": "writes a file", "file_print_level": "configures output_file",
           "file_append": "configures output_file", "option_file_name": "reads a file",
           "hsllib": "loads a library", "pardisolib": "loads a library"}


def _numeric(spec) -> bool:
    return len(spec) == 5 and spec[0] in (REAL, INT) and not isinstance(spec[1], str)


def _describe(spec) -> str:
    if _numeric(spec):
        kind, lo, lo_in, hi, hi_in = spec
        noun = "an integer" if kind == INT else "a number"
        parts = []
        if lo != -INF:
            parts.append(f"{'>=' if lo_in else '>'} {lo:g}")
        if hi != INF:
            parts.append(f"{'<=' if hi_in else '<'} {hi:g}")
        if kind == INT and hi == INF:
            parts.append(f"<= {INT_MAX}")
        return f"{noun} {' and '.join(parts)}" if parts else noun
    return "one of: " + ", ".join(f"'{w}'" for w in spec) + (" (or true/false)" if spec == YES_NO else "")


def check_option(name, value) -> str | None:
    """Why a study may not set IPOPT option `name` to `value`, or None when it may."""
    if name in REFUSED:
        return (f"IPOPT option '{name}' {REFUSED[name]}: a study may not set it (expected an option "
                "taking a number or a keyword, docs/studies.md, 'solver')")
    spec = OPTIONS.get(name)
    if spec is None:
        hint = get_close_matches(str(name), list(OPTIONS), n=1)
        extra = f" (did you mean '{hint[0]}'?)" if hint else " (docs/studies.md lists the allowed ones)"
        return f"unknown or not allowed IPOPT option '{name}'{extra}"
    if _numeric(spec):
        kind, lo, lo_in, hi, hi_in = spec
        ok_type = (isinstance(value, int) if kind == INT else isinstance(value, (int, float)))
        if isinstance(value, bool) or not ok_type or not math.isfinite(value):
            return f"got {value!r} (expected {_describe(spec)})"
        below = value < lo or (value == lo and not lo_in)
        above = value > hi or (value == hi and not hi_in) or (kind == INT and value > INT_MAX)
        if below or above:
            return f"got {value!r} (expected {_describe(spec)})"
        return None
    if spec == YES_NO and isinstance(value, bool):
        return None
    if not isinstance(value, str) or value not in spec:
        hint = get_close_matches(str(value), list(spec), n=1) if isinstance(value, str) else []
        extra = f"did you mean '{hint[0]}'?; " if hint else ""
        return f"got {value!r} ({extra}expected {_describe(spec)})"
    return None


def to_ipopt(name: str, value):
    """The value as IPOPT takes it: true/false -> 'yes'/'no', a number option as float."""
    spec = OPTIONS.get(name)
    if spec == YES_NO and isinstance(value, bool):
        return "yes" if value else "no"
    if spec is not None and _numeric(spec) and spec[0] == REAL and isinstance(value, int):
        return float(value)
    return value
