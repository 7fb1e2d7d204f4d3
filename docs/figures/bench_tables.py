"""Draw one figure per section of the benchmarks page from the page's own tables.

``python docs/figures/bench_tables.py`` reads the Markdown tables of
``docs/benchmarks.md`` (so a figure shows exactly the numbers of its table) and writes
``docs/figures/bench_*.png`` (committed; rerun after editing a table). The sampler
figure, drawn from the stored logs, is ``docs/figures/benchmarks.py``.
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).resolve().parent
PAGE = HERE.parent / "benchmarks.md"


def tables(section: str) -> list[list[dict[str, str]]]:
    """The tables of the ``## section`` (heading starts with it), rows as dicts."""
    text = PAGE.read_text()
    start = next(m.end() for m in re.finditer(r"^## (.*)$", text, re.M)
                 if m.group(1).startswith(section))
    end = text.find("\n## ", start)
    out, block = [], []
    for line in (text[start:end if end > 0 else None] + "\n").splitlines():
        if line.startswith("|"):
            block.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif block:
            head, rows = block[0], block[2:]
            out.append([dict(zip(head, r, strict=True)) for r in rows])
            block = []
    return out


def num(cell: str) -> float:
    """The leading number of a cell: ``**3.6x**`` 3.6, ``10^4`` 1e4, ``1.40e6 (0.43)``
    1.4e6, ``32 (159)`` 32; NaN when there is none."""
    cell = cell.replace("*", "").strip()
    m = re.match(r"10\^(\d+)", cell)
    if m:
        return 10.0 ** int(m.group(1))
    m = re.match(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", cell)
    return float(m.group()) if m else float("nan")


def paren(cell: str) -> float:
    """The number in brackets, the spread: ``1.40e6 (0.43)`` 0.43."""
    m = re.search(r"\(([\d.]+)\)", cell)
    return float(m.group(1)) if m else float("nan")


def save(fig, name: str) -> None:
    fig.tight_layout()
    fig.savefig(HERE / name, dpi=110)
    plt.close(fig)


def thresholds() -> None:
    rows = tables("Thresholds against the naive LP")[0]
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    x = range(len(rows))
    ax.bar([i - 0.2 for i in x], [num(r["toolkit median s"]) for r in rows], 0.4,
           label="toolkit")
    ax.bar([i + 0.2 for i in x], [num(r["naive median s"]) for r in rows], 0.4,
           label="naive bisection")
    ax.set_xticks(list(x), [r["family"] for r in rows])
    ax.set_yscale("log")
    ax.set_ylabel("median seconds per threshold")
    ax.legend()
    save(fig, "bench_thresholds.png")


def ipm() -> None:
    rows = tables("Yarn thresholds")[0]
    N = [num(r["N"]) for r in rows]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.loglog(N, [num(r["ipm route s"]) for r in rows], "o-", label="interior point")
    ax.loglog(N, [num(r["HiGHS route s"]) for r in rows], "s-", label="HiGHS simplex")
    ax.set_xlabel("N (contacts per fibre)")
    ax.set_ylabel("seconds per threshold")
    ax.legend()
    save(fig, "bench_ipm.png")


def edges() -> None:
    rows = tables("Random edges")[0]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for law, style in (("gaussian", "-"), ("exponential", "--")):
        sub = [r for r in rows if r["law"] == law]
        N = [num(r["N"]) for r in sub]
        ax.loglog(N, [num(r["rays/s"]) for r in sub], "o" + style, color="C0",
                  label=f"toolkit, {law}")
        ax.loglog(N, [num(r["reference rays/s"]) for r in sub], "s" + style, color="C1",
                  label=f"dense-SVD reference, {law}")
    ax.set_xlabel("N (contacts per fibre)")
    ax.set_ylabel("verified rays per second")
    ax.legend(fontsize=8)
    save(fig, "bench_edges.png")


def moves() -> None:
    rows = tables("Yarn move sets")[0]
    sets: dict[str, list[tuple[float, float]]] = {}
    N = 0.0
    for r in rows:
        N = num(r["N (dim)"]) if r["N (dim)"] else N
        label = re.sub(r"\s*\(.*?\)", "", r["move set"].replace("*", "")).strip()
        label = {"basis + window forests": "basis + windows",
                 "basis + 16 random spanning forests": "basis + 16 forests",
                 "basis + 4 short bases + windows": "default",
                 "default": "default"}.get(label, label)
        sets.setdefault(label, []).append((N, num(r["ESS / sweep"])))
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for label, pts in sets.items():
        ax.semilogy([p[0] for p in pts], [p[1] for p in pts], "o-", label=label,
                    lw=2.5 if label == "default" else 1.2)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("N (contacts per fibre)")
    ax.set_ylabel("ESS per sweep")
    ax.legend(fontsize=8)
    save(fig, "bench_moves.png")


def yarn_convergence() -> None:
    rows = [r for r in tables("Yarn convergence times")[0]
            if re.search(r"(\d+) of (\d+)", r["converged in 60 s"])]
    done = [int(re.search(r"(\d+) of", r["converged in 60 s"]).group(1)) for r in rows]
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    ax.barh([r["case"] for r in rows], done)
    ax.set_xlim(0, 8)
    ax.invert_yaxis()
    ax.set_xlabel("samples converged within 60 s (of 8)")
    save(fig, "bench_yarn_convergence.png")


def long_fibres() -> None:
    rows = tables("Long self-coupled fibres")[0]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for case, label in (("`threshold`", "Perron threshold"),
                        ("max-entropy setup", "max-entropy setup")):
        sub = [r for r in rows if r["case"].startswith(case)]
        N = [num(r["N"]) for r in sub]
        t = [num(r["median seconds"]) for r in sub]
        err = [num(r["spread"]) * v / 2 for r, v in zip(sub, t, strict=True)]
        ax.errorbar(N, t, yerr=err, fmt="o-", capsize=3, label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("N (contacts)")
    ax.set_ylabel("seconds, fresh process")
    ax.legend()
    save(fig, "bench_long.png")


def tree() -> None:
    steps, par = tables("Chains at their speed limit")[:2]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
    N = [num(r["N"]) for r in steps]
    v = [num(r["steps per s (spread)"]) for r in steps]
    a.errorbar(N, v, yerr=[paren(r["steps per s (spread)"]) * x / 2
                           for r, x in zip(steps, v, strict=True)], fmt="o-", capsize=3)
    a.set_xscale("log")
    a.set_ylim(0, 1.1 * max(v))
    a.set_xlabel("N (contacts)")
    a.set_ylabel("tree-kernel steps per second")
    labels = [r["N"] for r in par]
    x = range(len(par))
    for k, (col, lab) in enumerate((("ESS per s, one worker (spread)", "one worker"),
                                    ("two workers (spread)", "two workers"))):
        val = [num(r[col]) for r in par]
        b.bar([i + (k - 0.5) * 0.4 for i in x], val, 0.4, label=lab,
              yerr=[paren(r[col]) * y / 2 for r, y in zip(par, val, strict=True)], capsize=3)
    b.set_xticks(list(x), [f"N = {lab}" for lab in labels])
    b.set_yscale("log")
    b.set_ylabel("ESS per second, 2 chains")
    b.legend()
    save(fig, "bench_tree.png")


def main_job() -> None:
    rows = tables("The main job")[0]
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    ax.barh([r["part"] for r in rows], [num(r["wall seconds"]) for r in rows])
    ax.invert_yaxis()
    ax.set_xlabel("wall seconds")
    save(fig, "bench_main_job.png")


def main() -> None:
    for draw in (thresholds, ipm, edges, moves, yarn_convergence, long_fibres, tree,
                 main_job):
        draw()


if __name__ == "__main__":
    main()
