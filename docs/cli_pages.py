"""Write the command-line reference page from the studies' own parsers.

Each study's ``--help`` is run in this process (``studies.NAME.main(["--help"])``) and
its output written into one Markdown page, so the page is always what the parser says.
The studies are grouped by :data:`GROUPS`; each gets one example command (``--quick``
where the study has it, else :data:`EXAMPLES`), which ``docs/check_site.py`` parses
with the study's parser like every command of the docs. A study that no group names
lands in "Other studies". Run by ``docs/conf.py``; by hand:
``python docs/cli_pages.py OUT.md``.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import re
import sys
from pathlib import Path

HEADER = """\
# Command line

Every study is one module of `studies/`, run as `python -m studies NAME [options]` or,
once installed, `polycone NAME [options]` (the same parser; `polycone --version`). This
page is generated from the parsers themselves (`docs/cli_pages.py`, run by the build):
each study's options are exactly what its `--help` prints (unfold "all options").

Every study takes `--out DIR` (default `results/NAME`) and resumes from what it finds
there; most take `--quick`, `--workers` and `--scheduler` (see {doc}`/howto/cluster`).
What each study found is in {doc}`/findings/index`, its stored output in
{doc}`/gallery/index`.

```text
{usage}
```
"""

#: group title -> the studies in it, in reading order.
GROUPS: dict[str, list[str]] = {
    "The paper, in one command": ["paper"],
    "Thresholds": ["threshold", "fss", "long_fibre", "blends"],
    "Supercritical states and max entropy": ["slack", "profile", "max_entropy", "beta",
                                             "me_profile", "yarn_slack", "error_time"],
    "Mean-field theory": ["theory"],
    "Strength and failure": ["failure"],
    "Benchmarks": ["bench_threshold", "bench_edges", "bench_sampler", "bench_moves",
                   "bench_critical", "bench_tree", "bench_long", "bench_theory"],
}

#: example commands of the studies without ``--quick`` (as {doc}`/benchmarks` runs them)
EXAMPLES: dict[str, str] = {
    "bench_sampler": "polycone bench_sampler --N 200 --seconds 20 --hopsy-rounding none",
    "bench_moves": "polycone bench_moves --N 32 64 128 --draws 3000 2000 1200",
    "bench_critical": "polycone bench_critical --cases 64:0.01:60 --samples 4",
    "bench_tree": "polycone bench_tree --N 1000 10000 --steps 1000000 --repeats 3",
    "bench_long": "polycone bench_long --cases threshold setup",
}


def _help(name: str) -> str:
    os.environ["COLUMNS"] = "96"
    module = importlib.import_module(f"studies.{name}")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.suppress(SystemExit):
        module.main(["--help"])
    return buf.getvalue().rstrip()


def _prose(text: str) -> str:
    """A study's one-line description as page text: the angle brackets of its
    notation (``N<S>/<T>``) as mathematical brackets, so Markdown reads no tag, and
    its flags as code (typography would turn ``--quick`` into a dash)."""
    text = re.sub(r"(?<![\w`-])(--[\w-]+)", r"`\1`", text)  # flags as code, not dashes
    return re.sub(r"<(\w+)>", "\u27e8\\1\u27e9", text)


def _study(name: str, what: str) -> str:
    text = _help(name)
    example = (f"polycone {name} --quick" if "--quick" in text
               else EXAMPLES.get(name, f"polycone {name} --help"))
    return (f"### `{name}`\n\n{_prose(what)}.\n\n```bash\n{example}\n```\n\n"
            f"<details><summary>all options of <code>{name}</code></summary>\n\n"
            f"```text\n{text}\n```\n\n</details>\n")


def build(out: str | Path) -> Path:
    """Write the page to ``out`` (only when its text changed, so Sphinx rebuilds
    nothing else)."""
    from studies.__main__ import STUDIES, usage

    parts = [HEADER.replace("{usage}", usage())]
    named = {n for names in GROUPS.values() for n in names}
    groups = dict(GROUPS)
    other = [n for n in STUDIES if n not in named]
    if other:
        groups["Other studies"] = other
    for title, names in groups.items():
        parts.append(f"## {title}\n")
        parts += [_study(n, STUDIES[n]) for n in names if n in STUDIES]
    text = "\n".join(parts)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not out.exists() or out.read_text() != text:
        out.write_text(text)
    return out


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    print(build(sys.argv[1] if len(sys.argv) > 1 else "reference/cli.md"))
