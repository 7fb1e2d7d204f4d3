"""The one set of names for results and tables.

Every result's ``record()`` and every table a study writes uses only the names below
(``tests/test_vocabulary.py`` checks it), so that tables of different routes, tasks and
studies join and concatenate without renaming. A name is a column of :data:`COLUMNS`,
a name followed by a statistic of :data:`STATISTICS` (``strength_mean``,
``N_lam_c_median_se``; a statistic alone, ``median``, is one of the table's one
quantity, which its study names), a time ``<phase>_seconds`` with a phase of
:data:`PHASES`, an indexed family of :data:`FAMILIES` (``order_parameter_3``), a ratio
``ratio_<name>`` (``order_parameter`` over that column) or ``<name>_over_<name>``.

One meaning, one name:

* **time.** ``seconds`` is the wall time of what the row describes (one solve, one
  task, one table cell); ``task_seconds`` is the sum of the ``seconds`` of the tasks a
  summary row aggregates (their work, whatever the number of workers); the wall time
  of one phase of a run is ``<phase>_seconds`` (``solve_seconds``: the solver alone;
  ``sampling_seconds``: the chains alone); a time budget is ``max_seconds``.
* **threshold.** ``lam_c`` is a threshold ``<lambda>_c``, ``N_lam_c`` is ``N lam_c``
  (the paper's Fig. 3 axis); ``lam`` is the ``<lambda>`` a state is evaluated at,
  never a threshold; ``Lambda`` / ``Lambda_c`` are ``N lam / 2``, ``N lam_c / 2``.
* **order parameter.** ``order_parameter`` is ``N<S>/<T>`` of a state or the estimate
  of an ensemble, ``order_parameter_se`` its standard error; ``slack`` is reserved for
  the per-contact ``S_c`` (:meth:`polycone.Cone.slack`) and never a column.
* **samples.** ``sample`` is a disorder sample's index, ``seed`` the root seed (an int),
  ``eps`` the reduced distance ``lam / lam_c - 1`` (never ``epsilon``).

:data:`RENAMED` lists the names this module replaced (old -> new).
"""

from __future__ import annotations

import re
from collections.abc import Iterable

__all__ = ["COLUMNS", "FAMILIES", "FIT_COLUMNS", "PHASES", "RENAMED", "STATISTICS", "is_column",
           "unknown_columns", "check_columns"]

#: Name -> meaning of every column and record key.
COLUMNS: dict[str, str] = {
    # -- the shared vocabulary ----------------------------------------------------------
    "lam": "the mean transfer coefficient <lambda> a state or a cone is evaluated at",
    "lam_c": "a threshold <lambda>_c (inf: never locks)",
    "N_lam_c": "N lam_c, the threshold times the mean fibre length (paper Fig. 3)",
    "Lambda": "N lam / 2 (mean-field variable)",
    "Lambda_c": "N lam_c / 2",
    "eps": "reduced distance lam / lam_c - 1",
    "order_parameter": "N<S>/<T> of a state, or an ensemble's estimate of it",
    "lp_order_parameter": "N<S>/<T> from the LP objective (against the recomputed one)",
    "seconds": "wall time of what the row describes (a solve, a task, a table cell)",
    "task_seconds": "sum of the seconds of the tasks a summary row aggregates",
    "max_seconds": "a time budget in seconds",
    "seed": "root seed (int)",
    "sample": "disorder sample index",
    "chain_seed": "the spawn key of a sample's chain seed",
    "network": "ContactNetwork.identity() of the network",
    "network_fingerprint": "hash of the network's arrays (same sample, same network)",
    "n_solves": "LP solves", "n_unproven": "trials neither certified nor proven infeasible",
    "n_draws": "draws per chain", "n_warmup": "warm-up draws per chain",
    "n_chains": "chains", "n_steps": "kernel steps over all chains",
    "n_edges": "verified extreme rays", "n_failed": "rays that failed the check",
    "n_distinct": "distinct rays", "n_dense_rank": "rays tested by a dense SVD",
    "ess": "bulk effective sample size", "rhat": "rank-normalized split R-hat",
    "rhat_nested": "nested R-hat of superchains", "rel_mcse": "MCSE / |order_parameter|",
    "status": "outcome of a solve or task (ThresholdResult.status, an error's text)",
    "message": "a result's status in words", "success": "the status is a success",
    "lower": "proven lower end of a threshold bracket", "upper": "upper end of a bracket",
    "resolved": "the threshold is proven to rtol", "proof": "how a result was proven",
    "exact": "the threshold is an exact root", "method": "the route that gave a result",
    "iterations": "simplex iterations", "polish_rounds": "re-solves with zeros fixed",
    "ipm_iterations": "interior-point iterations of an LP solve",
    "lp_objective": "an LP's optimal objective value (NaN unless optimal)",
    "backend": "the LP back end that gave an answer ('highs-simplex', 'highs-ipm')",
    "n_retries": "LP attempts after the first, by the LP layer's retry rule",
    "max_residual": "worst residual of the independent check",
    "mean_error": "|<T> - 1| of the LP's tensions", "bound": "an upper bound (slack_bound)",
    "strength": "max <T> over cone(lam) and T <= 1", "strength_1": "strength after one break",
    "load_per_row": "sum T / sum_f N_f", "n_critical": "elements at T = 1",
    "rule": "how a broken element is chosen", "tie_break": "how ties are broken",
    "n_breaks": "breaks until collapse", "collapsed": "the cone ended {0}",
    "breaks_per_fiber": "n_breaks / n_fibers", "mean_position": "mean break position e/N_f",
    "n_elements": "elements", "n_fibers": "fibres", "n_contacts": "contacts",
    "n_unchecked": "steps whose tensions failed the check",
    "objective": "the random-cost law of the edges", "warm": "warm-started solves",
    "rank_test": "how extremality was tested",
    "superchains": "superchains (0: off)", "converged": "the stopping rule was met",
    "converged_rhat": "R-hat criterion met", "converged_ess": "ESS criterion met",
    "converged_mcse": "MCSE criterion met", "kernel": "Gibbs or hit-and-run kernel",
    "block": "draws per block", "n_moves": "step directions", "thin": "thinning",
    "dim": "polytope dimension", "depth": "depth of the chain starts",
    "n_dead_elements": "dead elements removed", "n_dead_contacts": "dead contacts removed",
    "n_empty_chords": "empty chords", "n_out_of_range": "out-of-range points",
    "n_infinite_chords": "chords unbounded on one side", "trace": "error-time trace (JSON)",
    "law": "the law a sampler draws from ('uniform', 'exponential')",
    "n_out_of_bounds": "steps that met a slack below -oob_tol (hit-and-run)",
    # -- network parameters ---------------------------------------------------------------
    "N": "mean fibre length (elements per fibre)", "m": "fibres per yarn cross-section",
    "r": "contacts per element pair", "sigma": "log-normal width of xi",
    "distribution": "the xi law", "variant": "yarn variant", "symmetrized": "symmetrized",
    "reference": "which lam_c eps refers to ('own', 'mean_field')",
    "target": "target relative MCSE", "budget": "sampling seconds per point",
    "threads": "threads per chain set",
    # -- study tables -------------------------------------------------------------------
    "scenario": "which curve or estimator a row belongs to", "model": "network model",
    "label": "a point's parameters in words", "statistic": "which statistic a row holds",
    "estimator": "the estimator of an error-time row", "value": "the estimate of a row "
    "whose estimator column names it (tables that mix estimators)",
    "error": "the error an estimate reached (error-time tables)", "window": "a fit window",
    "n": "samples of a summary row", "n_samples": "disorder samples",
    "new_samples": "samples computed in this run (not resumed)",
    "never": "samples that never lock", "unresolved": "samples with an unresolved threshold",
    "n_unresolved": "samples with an unresolved threshold", "n_never": "samples never locked",
    "mean_field": "the mean-field curve at the row's abscissa",
    "mean_field_norm": "the mean-field profile at unit mean",
    "mf": "the exact mean-field max-slack curve at eps", "mf_3416": "mf at eps_mf",
    "eq3": "the paper's eq. (3) at eps", "eps_mf": "eps against the mean-field Lambda_c",
    "eps_abs": "absolute distance Lambda - Lambda_c", "eps_lo": "lower end of an eps window",
    "eps_hi": "upper end of an eps window", "edge_se": "standard error over edges",
    "w": "band or core half-width of the mean-field state",
    "local_exponent": "d log(order_parameter) / d log(eps)",
    "beta": "an exponent of order_parameter ~ eps^beta", "se_mc": "Monte Carlo part of a se",
    "beta_fe": "beta of the fixed-effects fit", "beta_fe_chi2_dof": "its chi2 per dof",
    "beta_fe_model_se": "its window error", "beta_fe_samples_dropped": "its dropped samples",
    "beta_fe_se_boot": "its bootstrap error", "beta_fe_total_se": "its total error",
    "s": "arc length along a fibre, 0..1", "e": "element index along a fibre",
    "T": "tension", "T_rel": "tension over the fibre mean", "fiber": "fibre index",
    "T_critical": "the critical profile", "T_own_critical": "the sample's own critical state",
    "T_stretch_slip": "the stretch-and-slip profile", "T_max_slack": "the max-slack state",
    "state": "which state a profile is", "profile": "which profile a row holds",
    "lo": "lower bin edge", "hi": "upper bin edge", "density": "histogram density",
    "density_max_slack": "density of the max-slack state", "beyond": "mass beyond the bins",
    "max_slack_zero": "fraction of zero tensions in the max-slack state",
    "max_slack_order_parameter": "order_parameter of the max-slack state",
    "profile_rhat": "worst R-hat over a profile's components",
    "profile_ess": "smallest ESS over a profile's components",
    "closest": "the theory curve closest to the data", "noise_rms": "rms of the noise alone",
    "stretch_slip_w": "w of stretch and slip at the row's eps",
    "rms_critical": "rms distance to the critical profile",
    "rms_own_critical": "rms distance to the own critical state",
    "rms_stretch_slip": "rms distance to stretch and slip",
    "rms_max_slack": "rms distance to the max-slack state",
    "factor": "lam / lam_c", "shape": "Weibull shape", "scale": "Weibull scale",
    "first_break_drop": "relative strength lost at the first break",
    "first_break_collapse": "fraction collapsed by the first break",
    "all_proven": "every collapse proven", "curve": "strength after each break (JSON)",
    "positions": "break positions (JSON)", "piece_positions": "positions in pieces (JSON)",
    "N1_lam_c": "N of the first fibre type times lam_c", "scan": "which blend scan",
    "length": "fibre-length law", "cv": "coefficient of variation of the lengths",
    "phi": "blend fraction", "blend_N": "length of the second type",
    "blend_xi_scale": "xi scale of the second type", "length_fraction": "length fraction",
    "xi_mean": "mean xi", "N_mean": "mean fibre length",
    "cell": "a yarn-length cell", "route": "threshold route", "routes": "routes used",
    "proofs": "proofs used", "failed": "the task failed", "fingerprint": "network hash",
    "local_lock": "the threshold is a local lock", "max_gap": "largest gap",
    "min_gap": "smallest gap", "offset": "fibre offset (family offset_<k>)",
    "local_lock_frac": "fraction of local locks", "never_frac": "fraction never locked",
    "width": "robust width of a threshold distribution (IQR / 1.349)",
    "passed": "a stopping-rule check passed",
    "rel_bracket": "(lam_c - lower) / lam_c of a threshold bracket",
    "block_size": "elements of the Perron block", "n_products": "products with the matrix",
    "bins": "bins of a profile", "bin": "bin index", "rms": "rms distance to a reference",
    "rms_debiased": "rms with the sampling noise subtracted",
    "x": "abscissa of a collapse", "y": "ordinate of a collapse",
    "X": "x N^b (collapse coordinates)", "Y": "y N^a (collapse coordinates)",
    "paper": "the paper's value", "source": "where a row's number comes from",
    "beta_model_se": "the window (model) part of beta's error",
    "beta_total_se": "beta's total error (statistical and window parts)",
    "A": "amplitude of a power law A eps^beta", "chi2_red": "chi2 per degree of freedom",
    "n_points": "points in a fit", "samples": "disorder samples used in a fit",
    "samples_dropped": "samples dropped from a fit", "fit_max": "upper end of a fit window",
    "start": "how a random edge's simplex started ('ipm', 'warm' or 'cold')",
    "sizes": "the sizes N a limit is taken over", "largest_N": "the largest of them",
    "beta_largest_N": "the local exponent at the largest N",
    "beta_inf": "the N -> infinity limit of a local exponent",
    "chi2": "chi2 of a fit", "dof": "degrees of freedom of a fit",
    "mean_field_max_slack": "the mean-field max-slack local exponent over the same window",
    "stopping_rule": "the stopping rule of a chain run (a study's name for it; 'lp': none)",
    "z": "a difference in units of its standard error",
    # -- benchmark tables ----------------------------------------------------------------
    "seconds_per_edge": "wall seconds of random_edges per draw, everything included",
    "edges_per_cold": "verified edges per cold max-slack solve time (wall, one process)",
    "edges_per_cold_cpu": "verified edges per cold max-slack solve time (CPU seconds)",
    "rays_per_second": "verified rays per second of the timed part (the table says which)",
    "same_rays": "the row drew the reference row's rays on the draws both made",
    "draw": "index of a draw of random_edges",
    "proven": "the basis certificate proved the ray extreme",
    "below_floor": "the ray has loaded contacts below the check's floating-point floor",
    "n_support": "elements with tension (the state's support)",
    "local_floor": "Cone.check's floor: contacts below it times max(T) are decided exactly",
    "n_below_floor": "loaded contacts below the floor (decided exactly)",
    "exact_scope": "where Cone.check decides those contacts exactly ('local', 'global')",
    "exact_verdict": "ConeCheck.exact: the exact fallback's verdict (None: not needed)",
    "ok": "the state passed Cone.check",
    "timed_out": "the run was stopped at its time limit (max_seconds)",
    "case": "which benchmark case a row measures", "workers": "worker threads of a run",
    "certified": "the threshold's certificate held (its state passes Cone.check at lam_c)",
    "setup": "how a polytope was set up",
    "mcse": "Monte Carlo standard error of a chain average", "n_runs": "runs of a summary row",
    "peak_rss_mb": "peak resident memory of a process, MB",
    "cpu_time": "CPU seconds of a process over what the row describes (all its threads)",
    "rhat_mcse_cpu_time": "cpu_time until R-hat < 1.01 with rel_mcse <= 1% first held",
    "rhat_mcse_ess400_cpu_time": "the same with ESS >= 400 too",
    "steps_per_second": "kernel steps per wall second",
    "steps_per_cpu_second": "kernel steps per CPU second of the sampling thread",
    "speed_ratio": "steps_per_second over the first N's, same run",
    "cpu_speed_ratio": "steps_per_cpu_second over the first N's, same run",
    "ess_per_sweep": "bulk ESS of order_parameter per sweep (dim steps), over all chains",
    "ess_per_second": "bulk ESS of order_parameter per wall second",
    "speedup": "a rate over its reference's in the same run (the table names the "
    "reference: the same size and law, or one worker against several on the same draws)",
    "cores": "CPU seconds per wall second a run got",
    "ess_per_second_one_worker": "ess_per_second of chains on one worker thread",
    "ess_per_second_workers": "ess_per_second of the same chains on several",
    "cores_one_worker": "cores of the run on one worker thread",
    "cores_workers": "cores of the run on several",
    "setup_cpu_time": "the part of cpu_time before sampling (polytope, starts, pilot)",
    "sampler": "which sampler a benchmark row ran ('default', 'augmented', 'rounded')",
    "axes": "principal axes added as dense steps",
    "pilot": "pilot draws per chain",
    "refresh": "draws per chain after which the axes were computed again",
    "n_dense": "dense steps per draw",
    "rel_diff": "relative difference of two routes' lam_c on one network",
}

#: Statistic suffixes: ``<name>_<stat>`` is a column for every column ``name``.
STATISTICS: dict[str, str] = {
    "se": "standard error", "sd": "standard deviation", "mean": "mean", "median": "median",
    "cv": "coefficient of variation", "lo95": "lower end of a 95% interval",
    "hi95": "upper end of a 95% interval", "min": "minimum", "max": "maximum",
    "lower": "proven lower end", "frac": "fraction", "error": "numerical error estimate",
    "spread": "(max - min) / median over repeats",
}

#: Phases of a run whose wall time is ``<phase>_seconds``.
PHASES: dict[str, str] = {
    "setup": "polytope and interior-point LP", "starts": "chain starts",
    "compile": "first kernel call (numba compilation or cache load)",
    "sampling": "the chains alone", "solve": "the solver alone",
    "verify": "the extremality tests", "threshold": "the threshold that defines eps",
    "failure": "progressive failure",
    "cold": "one cold max-slack solve of the same polytope (median of three)",
    "check": "one Cone.check of a state",
    "ipm": "the interior-point guess of a random edge's start",
    "lp": "HiGHS's LP solves (of one random edge, with its cone check; or the threshold's "
    "LP route from cold, threshold(method='lp'))",
    "cold_cpu": "CPU seconds of the cold max-slack solve",
    "ipm_cpu": "CPU seconds of the interior-point guess",
    "lp_cpu": "CPU seconds of HiGHS for one random edge",
    "verify_cpu": "CPU seconds of one extremality test",
    "build": "building the network", "rhat_mcse": "until R-hat < 1.01 with rel_mcse <= 1% "
    "first held (everything included)", "rhat_mcse_ess400": "the same with ESS >= 400 too",
    "one_worker": "the chains on one worker thread",
    "workers": "the chains on several worker threads",
    "crossover": "HiGHS's crossover from an interior point",
}

#: Indexed families: ``<prefix>_<k>`` with an integer ``k``.
FAMILIES: dict[str, str] = {
    "order_parameter": "N<S>/<T> at grid point k",
    "profile": "mean tension in bin k",
    "offset": "offset of fibre k",
}

#: The columns of a long table of a disorder-mean curve, as the fits read it
#: (:func:`ensembles.disorder.fixed_effects.fit_power_law_fixed_effects` and its kin): sample,
#: abscissa, value, standard error.
FIT_COLUMNS: tuple[str, str, str, str] = ("sample", "eps", "order_parameter",
                                          "order_parameter_se")

#: Old name -> its vocabulary name (the renames of this module).
RENAMED: dict[str, str] = {
    "N_lam": "N_lam_c", "wall_seconds": "seconds", "cpu_seconds": "task_seconds",
    "epsilon": "eps", "seconds_setup": "setup_seconds", "seconds_starts": "starts_seconds",
    "seconds_compile": "compile_seconds", "seconds_sampling": "sampling_seconds",
    "slack (a result's N<S>/<T>)": "order_parameter",
    "lp_slack": "lp_order_parameter",
}

_FAMILY = re.compile(r"^(?P<prefix>.+)_(?P<k>\d+)$")


def is_column(name: str) -> bool:
    """Whether ``name`` is a vocabulary name (module docstring)."""
    if name in COLUMNS:
        return True
    m = _FAMILY.match(name)
    if m and m["prefix"] in FAMILIES:
        return True
    base, _, suffix = name.rpartition("_")
    if suffix == "seconds" and base in PHASES:
        return True
    if suffix in STATISTICS:  # a statistic of a column, of a statistic, or of the row's
        return not base or base in STATISTICS or is_column(base)  # one quantity
    if name.startswith("ratio_"):  # order_parameter / a column
        return is_column(name[len("ratio_"):])
    num, over, den = name.partition("_over_")
    return bool(over) and is_column(num) and is_column(den)


def unknown_columns(names: Iterable[str]) -> list[str]:
    """The names of ``names`` that are not vocabulary names, in their order."""
    return [str(n) for n in names if not is_column(str(n))]


def check_columns(names: Iterable[str], where: str = "table") -> None:
    """Raise ``ValueError`` naming every name of ``names`` outside the vocabulary."""
    bad = unknown_columns(names)
    if bad:
        hint = [f"{b} -> {RENAMED[b]}" for b in bad if b in RENAMED]
        raise ValueError(f"{where}: columns outside polycone.vocabulary: {bad}"
                         + (f" (renamed: {', '.join(hint)})" if hint else ""))
