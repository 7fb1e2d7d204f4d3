"""``python -m studies NAME [options]``: run one study (``--help`` for its options)."""

import importlib
import sys

STUDIES = {
    "threshold": "N<lambda_c> against N for the yarn models (paper Fig. 3c)",
    "theory": "mean-field curves: critical profile, max slack, stretch and slip",
    "profile": "mean tension along a fiber just above threshold (paper Fig. 4)",
    "slack": "max slack and random-edge slack vs epsilon (paper Fig. 5, LP parts)",
    "bench_edges": "random extreme rays per second, warm vs cold",
    "bench_threshold": "toolkit threshold against cold linprog bisection",
    "bench_yarn_lp": "interior-point yarn threshold bracket against the HiGHS route",
    "bench_theory": "mean-field solver: grid size vs seconds vs error",
    "max_entropy": "max-entropy N<S>/<T> vs epsilon by Gibbs hit-and-run (paper Fig. 5)",
    "bench_sampler": "effective samples per second against hopsy",
    "bench_moves": "yarn mixing by move set: ESS per sweep and cost per sweep",
    "bench_critical": "yarn max-entropy chains near the threshold to R-hat, ESS and MCSE",
    "bench_tree": "segment-tree Gibbs layout against blocks on long self-coupled fibres",
    "fss": "finite-size scaling of thresholds; critical exponents beta with errors",
    "error_time": "error reached against wall seconds, every estimator",
    "beta": "the max-entropy exponent beta as N -> infinity (local exponents, collapse)",
    "beta_me": "beta_ME at eps 1e-3..1, N 10^3..10^6: local exponents, limits (resumable)",
    "beta_yarn": "the yarn's beta_ME and max-slack beta, N 32..512, eps 1e-3..10 (resumable)",
    "me_profile": "max-entropy tension profile T(s) against critical, stretch-slip, max slack",
    "paper": "the paper's studies in order (quick mode: --quick)",
    "blends": "thresholds vs fibre-length CV and two-type blend fraction (length, friction)",
    "yarn_slack": "the Fig. 5 yarn claim: edge averages against max entropy as N grows",
    "failure": "yarn strength, Weibull fit, progressive failure vs N, fibre bundle comparison",
    "bench_long": "long self-coupled fibres: Perron thresholds, setup and chains to N = 10^6",
    "long_fibre": "self-coupled Lambda_c and critical profile to N = 10^6 (Perron thresholds)",
    "yarn_length": "yarn N lam_c to N = 4096 (Fig. 3b at length): widths, offsets, m -> inf",
}


def usage(prog: str = "python -m studies") -> str:
    """The list of studies, as ``--help`` prints it."""
    lines = [f"usage: {prog} NAME [options]: run one study (``{prog} NAME --help`` for "
             "its options)", "", "studies:"]
    lines += [f"  {name:16s} {what}" for name, what in STUDIES.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None, prog: str = "python -m studies") -> None:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in STUDIES:
        print(usage(prog))
        if argv and argv[0] not in ("-h", "--help"):
            print(f"\n{prog}: error: unknown study {argv[0]!r}", file=sys.stderr)
        sys.exit(0 if not argv or argv[0] in ("-h", "--help") else 2)
    # the study's parser limits BLAS threads (--blas-threads, studies._common.start)
    importlib.import_module(f"studies.{argv[0]}").main(argv[1:])


if __name__ == "__main__":
    main()
