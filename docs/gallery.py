"""Generate the results gallery from what is stored in ``studies/results/``.

One page per study: its figures (``*.png``), the tables of its printed logs (``*.log``,
comment lines dropped) and the command that made them. Nothing here is written by hand
except :data:`STUDIES`, the one mapping from a study to its files and commands; a file
in ``studies/results/`` that no entry claims lands on the page "Other results", so a
new result shows up at once and can then be given its entry. The quick paper report
(``paper_quick/report.md``, with its figures beside it) is a page of its own.

Run by ``docs/conf.py`` at every build; by hand: ``python docs/gallery.py OUT_DIR``.
"""

from __future__ import annotations

import fnmatch
import json
import os
import re
import sys
from pathlib import Path

#: study -> title, what it shows, the result files it owns (glob patterns, in order),
#: and the commands that made them (as the study's own documentation gives them).
STUDIES: dict[str, dict] = {
    "long_fibre": {
        "findings": "long_fibre",
        "title": "The long-fibre limit: Lambda_c and the critical profile to N = 10^6",
        "files": ["long_fibre.png", "long_fibre.log", "long_fibre.json"],
        "commands": ["python -m studies long_fibre --N 1000 10000 100000 1000000 "
                     "--samples 1000 1000 1000 1000"],
        "text": "Perron thresholds of self-coupled fibres: mean, median and width of "
                "`Lambda_c` against N with the extrapolation against `4 x0^2`, and the "
                "averaged critical profile against the mean field.",
    },
    "yarn_length": {
        "findings": "yarn_length",
        "title": "Yarn thresholds at length (Fig. 3b): pilot",
        "files": ["yarn_length_pilot_*.png", "yarn_length_pilot.log",
                  "yarn_length_pilot.json"],
        "commands": ["python -m studies yarn_length --cells m6 --N 32 64 128 --samples 100  "
                     "# one piece of the pilot; the others and --collect on the findings page"],
        "text": "Per-sample yarn thresholds over cells of variant, m and sigma against N: "
                "widths, the distribution at the largest N, the row offsets, extrapolations "
                "in N and m, and the yarn fibres' critical profile. A pilot on the LP route.",
    },
    "bench_long": {
        "findings": "long_fibre",
        "title": "Long self-coupled fibres: thresholds, setup and chains",
        "files": ["bench_long_*.log"],
        "commands": ["python -m studies bench_long --cases threshold setup",
                     "python -m studies bench_long --cases me --me-N 20000 100000 "
                     "--repeats 2 --me-budget 240"],
        "text": "Perron thresholds, the max-entropy setup and chains on long fibres, each "
                "case in a fresh process, medians over fibres, peak memory.",
    },
    "threshold": {
        "findings": "threshold",
        "title": "Thresholds against N (paper Fig. 3c)",
        "files": ["threshold.png"],
        "commands": [
            "python -m studies threshold --out results/threshold_full  # full: 13 300 samples",
            "python -m studies threshold --quick  # the same picture, 150 samples",
        ],
        "text": "Mean, median and the 1/2 crossing of the locking probability of "
                "$N\\langle\\lambda_c\\rangle$ per point; the paper's $7.3 \\pm 0.2$ is the median "
                "(typical sample). The full-mode table and its reading are in "
                "{doc}`/findings/threshold`; the methods behind each threshold in "
                "{doc}`/explanation/thresholds`.",
    },
    "fss": {
        "findings": "exponents",
        "title": "Finite-size scaling of thresholds and exponents",
        "files": ["fss_quick.png"],
        "commands": ["python -m studies paper --quick --only fss"],
        "text": "Threshold extrapolations `a + b N^-omega`, widths and the max-slack collapse, "
                "quick mode (numbers in the paper report's `fss` part).",
    },
    "max_entropy": {
        "findings": "exponents",
        "title": "Max entropy at N = 2000 (paper Fig. 5)",
        "files": ["max_entropy_N2000.png"],
        "commands": ["python -m studies max_entropy --N 2000 --eps 0.01 0.03 0.1 0.3 1 3 "
                     "--budget 40 --out results/max_entropy_N2000"],
        "text": "Two self-coupled samples, epsilon relative to each sample's own threshold; "
                "every point converged (R-hat < 1.01 over 4 chains, relative MCSE <= 0.1%).",
    },
    "beta": {
        "findings": "exponents",
        "title": "beta in the long-fibre limit",
        "files": ["beta_max_slack.png", "beta_max_slack.log"],
        "commands": ["python -m studies beta --scenarios max_slack --N 500 1000 2000 5000 "
                     "--slack-samples 16 --workers 1"],
        "text": "The method checked on max slack, where the mean-field exponent 1/2 is exact: "
                "window exponents per N and their extrapolation `beta_inf + b N^-omega`.",
    },
    "me_profile": {
        "findings": "me_profile",
        "title": "Max-entropy tension profile",
        "files": ["me_profile_self_coupled.png", "me_profile_yarn.png", "me_profile_full.log",
                  "me_profile_yarn_eps0.01_400s.log", "me_profile_distances.json",
                  "me_profile_own_critical_N2000.png", "me_profile_own_critical_N2000.log"],
        "commands": [
            "python -m studies me_profile    # full mode",
            "python -m studies me_profile --models self_coupled --N 2000 --eps 0.01 0.1 1 "
            "--seconds 10 --samples 16    # against each sample's own critical state",
            "python -m studies me_profile --models yarn --eps 0.01 --yarn-seconds 400 "
            "--keep-every 40    # the 400 s convergence check",
        ],
        "text": "`T(s)` under max entropy with MCSE bands against the mean-field critical "
                "profile, stretch and slip and the LP max-slack state of the same sample.",
    },
    "yarn_slack": {
        "findings": "yarn_slack",
        "title": "The Fig. 5 yarn claim",
        "files": ["yarn_slack_fig5.png", "yarn_slack_full.log"],
        "commands": ["python -m studies yarn_slack --N 32 64 128 --samples 16 16 16 "
                     "--eps 0.01 0.1 1 10 100 --edges 100 --me-seconds 20 --me-target 0.01 "
                     "--sc-N 2000"],
        "text": "Edge averages (Gaussian and exponential cost laws) against max entropy as N "
                "grows: the ratio falls with N at every eps, so the caption's claim does not hold.",
    },
    "blends": {
        "findings": "blends",
        "title": "Fibre blends",
        "files": ["blends.png", "blends_full.log", "blends_quick.png", "blends_quick.log"],
        "commands": ["python -m studies blends --out results/blends_full    # full mode",
                     "python -m studies blends --quick --out results/blends_quick"],
        "text": "Thresholds against the fibre-length CV and the blend fraction of long and of "
                "low-friction fibres (definitions in {doc}`/howto/blends_failure`).",
    },
    "failure": {
        "findings": "failure",
        "title": "Strength and progressive failure",
        "files": ["failure.png", "failure_full.log", "failure_quick.png", "failure_quick.log"],
        "commands": ["python -m studies failure --out results/failure_full    # full mode",
                     "python -m studies failure --quick --out results/failure_quick"],
        "text": "Strength, Weibull fit, failure curves and breaks to collapse against N at "
                "1.5 and 3 times each sample's threshold, with the fibre-bundle comparison.",
    },
    "bench_moves": {
        "title": "Benchmark: yarn mixing by move set",
        "files": ["bench_moves.log"],
        "commands": ["python -m studies bench_moves --N 32 64 128 --draws 3000 2000 1200 "
                     "--seed 3"],
        "text": "ESS per sweep and cost per sweep of each move set (see {doc}`/benchmarks`).",
    },
    "bench_critical": {
        "title": "Benchmark: yarn chains near the threshold",
        "files": ["bench_critical_N64.log", "bench_critical_N64_seeds1004.log",
                  "bench_critical_N128.log", "bench_critical_N128_seeds1002.log",
                  "bench_critical_N128_seeds1004.log",
                  "bench_critical_N128_axes24.log"],
        "commands": ["python -m studies bench_critical --cases 64:0.01:60 --samples 4 "
                     "--samplers default augmented",
                     "python -m studies bench_critical --cases 64:0.01:60 --samples 4 "
                     "--first-seed 1004 --samplers default augmented",
                     "python -m studies bench_critical --cases 128:0.01:60 --samples 2 "
                     "--samplers default augmented",
                     "python -m studies bench_critical --cases 128:0.01:60 --samples 2 "
                     "--first-seed 1002 --samplers default augmented",
                     "python -m studies bench_critical --cases 128:0.01:60 --samples 2 "
                     "--first-seed 1004 --samplers default augmented",
                     "python -m studies bench_critical --cases 128:0.01:60 --samples 2 "
                     "--samplers augmented --axes 24"],
        "text": "Convergence within a CPU budget near the threshold, the sampler against its "
                "augmented variant (see {doc}`/benchmarks`).",
    },
    "bench_sampler": {
        "title": "Benchmark: the sampler against hopsy",
        "files": ["bench_sampler_N200_N1000.log", "bench_sampler_N2000.log",
                  "bench_sampler_yarn_20s.log", "bench_sampler_yarn_120s.log",
                  "bench_sampler_yarn_targets.log"],
        "commands": [
            "python -m studies.bench_sampler --N 200 1000 --seconds 20 --hopsy-rounding none "
            "polyround-nosimplify polyround --hopsy-limit 1200 1200 600 --seed 7",
            "python -m studies.bench_sampler --N 2000 --hopsy-max-N 2000 --seconds 20 "
            "--hopsy-rounding none polyround-nosimplify polyround --hopsy-limit 1800 2400 600 "
            "--seed 7",
            "python -m studies bench_sampler --family yarn --N 32 64 128 --net-seed 3 --seconds 20 "
            "--kernels blocks scan blocks-basis --hopsy-rounding none polyround-nosimplify "
            "--hopsy-limit 300 --hopsy-max-N 128 --seed 7",
            "python -m studies bench_sampler --family yarn --N 32 64 --net-seed 3 --seconds 120 "
            "--kernels scan blocks-basis --hopsy-rounding none --hopsy-methods coordinate "
            "--hopsy-limit 600 --seed 7",
            "python -m studies bench_sampler --family yarn --N 32 --no-hopsy --kernels scan "
            "--seconds 1 --seed 3 --yarn-near --yarn256",
        ],
        "text": "Effective samples per second against hopsy (see {doc}`/benchmarks`).",
    },
}

#: the quick paper report, as ``polycone paper --quick`` wrote it, and its figures
REPORT = "paper_quick/report.md"



def report_page(report: Path, rel: str) -> str:
    """The stored paper report as page text: headings one level down, and each figure a
    full-width figure directive (so it links to the full image) at its stored path."""
    out, fenced = [], False
    for line in report.read_text().splitlines():
        if line.startswith("```"):
            fenced = not fenced
        m = None if fenced else re.fullmatch(r"!\[([^\]]*)\]\(([^)\s]+)\)", line.strip())
        if m:
            out.append(f"```{{figure}} {rel}/{m.group(2)}\n:alt: {m.group(1)}\n"
                       f":width: 100%\n```")
        elif not fenced and line.startswith("#"):
            out.append("#" + line)
        else:
            out.append(line)
    return "\n".join(out) + "\n"

def log_table(path: Path) -> str:
    """The printed tables of a log: comment lines (``#``), run stamps (``===``) and
    progress bars dropped."""
    keep = []
    for line in path.read_text(errors="replace").splitlines():
        s = line.strip()
        if s.startswith(("#", "===", "---")) or "it/s]" in s or "s/it]" in s:
            continue
        keep.append(line.rstrip())
    while keep and not keep[0].strip():
        keep.pop(0)
    return "\n".join(keep).rstrip()


def _fence(text: str, lang: str = "text") -> str:
    ticks = "````" if "```" in text else "```"
    return f"{ticks}{lang}\n{text}\n{ticks}\n"


def study_page(name: str, entry: dict, files: list[Path], rel: str) -> str:
    out = [f"# {entry['title']}\n", f"{entry['text']}\n"]
    if entry.get("findings"):
        out.append(f"What it showed, with its caveats: {{doc}}`/findings/{entry['findings']}`.\n")
    out += [
           "## Command\n", _fence("\n".join(entry["commands"]), "bash")]
    figures = [f for f in files if f.suffix == ".png"]
    if figures:
        out.append("## Figures\n")
        for f in figures:
            out.append(f"```{{figure}} {rel}/{f.name}\n:alt: {f.stem}\n:width: 100%\n\n"
                       f"`studies/results/{f.name}`\n```\n")
    for f in files:
        if f.suffix == ".log":
            out += [f"## Log: `{f.name}`\n", _fence(log_table(f))]
        elif f.suffix == ".json":
            data = json.loads(f.read_text())
            text = json.dumps(data, indent=1)
            # NaN and infinity are not JSON: such a table is shown as plain text
            lang = "json" if "NaN" not in text and "Infinity" not in text else "text"
            out += [f"## Table: `{f.name}`\n", _fence(text[:20000], lang)]
    if not figures and not any(f.suffix in (".log", ".json") for f in files):
        out.append("*No stored result files for this study yet.*\n")
    return "\n".join(out)


THUMB_WIDTH = 200  # px: thumbnails are made at the size they are shown


def thumbnails(out_dir: Path, results: Path, order: list[str]) -> str:
    """A table of thumbnails, one per study with a figure (its first), each a link to
    its page; the small images are written into ``out_dir/thumbs`` (by Pillow, which
    matplotlib brings; without it, no table)."""
    try:
        from PIL import Image
    except ImportError:
        return ""
    (out_dir / "thumbs").mkdir(parents=True, exist_ok=True)
    cells = []
    for name in order:
        entry = STUDIES.get(name)
        first = next((results / f for f in (entry or {}).get("files", [])
                      if f.endswith(".png") and (results / f).exists()), None)
        if first is None:
            continue
        thumb = out_dir / "thumbs" / first.name
        if not thumb.exists() or thumb.stat().st_mtime < first.stat().st_mtime:
            with Image.open(first) as im:
                im.thumbnail((THUMB_WIDTH, 10 * THUMB_WIDTH))
                im.save(thumb)
        cells.append(f"[![{name}](thumbs/{first.name})]({name}.md)<br>"
                     f"[{entry['title']}]({name}.md)")
    if not cells:
        return ""
    rows = [cells[k:k + 3] + [""] * (3 - len(cells[k:k + 3])) for k in range(0, len(cells), 3)]
    lines = ["| " + " | ".join(r) + " |" for r in rows]
    # the first row of thumbnails is the table's head (Markdown tables need one)
    return "\n".join([lines[0], "|---|---|---|"] + lines[1:]) + "\n\n"


def build(out_dir: str | Path, results: str | Path) -> list[Path]:
    """Write the gallery pages into ``out_dir`` from ``results``; returns the pages.
    Pages are rewritten only when their text changes."""
    out_dir, results = Path(out_dir), Path(results)
    out_dir.mkdir(parents=True, exist_ok=True)
    rel = os.path.relpath(results, out_dir).replace(os.sep, "/")
    stored = sorted(p for p in results.iterdir() if p.is_file()
                    and p.suffix in (".png", ".log", ".json", ".md"))
    claimed: set[Path] = set()
    pages: dict[str, str] = {}
    for name, entry in STUDIES.items():
        files = [p for pat in entry["files"] for p in stored if fnmatch.fnmatch(p.name, pat)]
        claimed.update(files)
        if files:
            pages[name] = study_page(name, entry, files, rel)
    if (results / REPORT).exists():
        claimed.add(results / REPORT)
        pages["paper_report"] = (
            "# Paper report (quick mode)\n\nWritten by `polycone paper --quick` (the main "
            "job of the README; it writes `results/paper/report.md` and each part's tables "
            "and figures beside it), stored with its figures as "
            f"`studies/results/{REPORT}`. Its header gives the date it was made, the code "
            "version and the command; each part says what its quick mode gives up against "
            "the full one.\n\n"
            + report_page(results / REPORT, f"{rel}/{Path(REPORT).parent.as_posix()}"))
    other = [p for p in stored if p not in claimed]
    if other:
        pages["other"] = "# Other results\n\nStored in `studies/results/` but not yet given a " \
            "gallery entry (`STUDIES` in `docs/gallery.py`).\n\n" + "\n".join(
                (f"```{{figure}} {rel}/{p.name}\n:width: 100%\n\n`{p.name}`\n```\n"
                 if p.suffix == ".png" else f"## `{p.name}`\n\n" + _fence(
                     log_table(p) if p.suffix == ".log" else p.read_text()[:20000]))
                for p in other)
    order = ["paper_report"] + [n for n in STUDIES if n in pages] + (["other"] if other else [])
    index = ("# Results gallery\n\nOne page per study, generated at every build by "
             "`docs/gallery.py` from the figures, logs and reports stored in "
             "`studies/results/`. Each page gives the command that made its files.\n\n"
             + thumbnails(out_dir, results, order) +
             "```{toctree}\n:maxdepth: 1\n\n" + "\n".join(order) + "\n```\n")
    pages["index"] = index
    written = []
    for stem, text in pages.items():
        path = out_dir / f"{stem}.md"
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
        written.append(path)
    for stale in out_dir.glob("*.md"):
        if stale not in written:
            stale.unlink()
    return written


if __name__ == "__main__":
    here = Path(__file__).resolve().parent
    for p in build(sys.argv[1] if len(sys.argv) > 1 else here / "gallery",
                   here.parent / "studies" / "results"):
        print(p)
