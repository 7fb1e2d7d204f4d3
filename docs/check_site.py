"""Browser check of the built site: ``python docs/check_site.py [BUILD_DIR]``.

Serves ``docs/_build/html`` on 127.0.0.1 (a free port), then

* parses every HTML page: each ``<img src>`` and each internal ``href`` must resolve to
  a file of the build (anchors are checked against the target page's ids);
* fetches every page over HTTP from that server;
* renders in headless Chromium (``--dump-dom``) every page with math and the screenshot
  pages: each must load, and on pages with math MathJax's output (``mjx-container``)
  must be in the rendered DOM;
* takes screenshots of the index, one tutorial and the paper report page into
  ``docs/_build/screenshots/``.

Exits non-zero on any failure. Needs Debian's ``chromium`` (or ``CHROMIUM=path``).
"""

from __future__ import annotations

import functools
import http.server
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

SHOTS = {"index.html": "index.png", "tutorials/01_first_threshold.html": "tutorial.png",
         "gallery/paper_report.html": "paper_report.png"}
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--no-first-run", "--hide-scrollbars"]


class _Links(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.links: list[tuple[str, str]] = []
        self.ids: set[str] = set()
        self.math = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img" and a.get("src"):
            self.links.append(("img", a["src"]))
        if tag == "a" and a.get("href"):
            self.links.append(("a", a["href"]))
        if tag == "link" and a.get("href") and a.get("rel") in ("stylesheet",):
            self.links.append(("css", a["href"]))
        if "math" in (a.get("class") or "").split():
            self.math = True


def _parse(path: Path) -> _Links:
    p = _Links()
    p.feed(path.read_text(errors="replace"))
    return p


def check_links(root: Path) -> tuple[list[str], list[Path]]:
    errors, math_pages = [], []
    pages = sorted(p for p in root.rglob("*.html") if "_static" not in p.parts)
    parsed = {p: _parse(p) for p in pages}
    for page, p in parsed.items():
        if p.math:
            math_pages.append(page)
        for kind, url in p.links:
            parts = urlsplit(url)
            if parts.scheme or parts.netloc or url.startswith(("mailto:", "javascript:")):
                continue
            target = page if not parts.path else (page.parent / unquote(parts.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                errors.append(f"{page.relative_to(root)}: broken {kind} {url}")
                continue
            if parts.fragment and target.suffix == ".html" and kind == "a":
                ids = parsed[target].ids if target in parsed else _parse(target).ids
                if unquote(parts.fragment) not in ids:
                    errors.append(f"{page.relative_to(root)}: missing anchor {url}")
    return errors, math_pages


def _chromium() -> str:
    for c in (os.environ.get("CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if c and shutil.which(c):
            return shutil.which(c)
    sys.exit("check_site: no chromium found (apt-get install chromium)")


def _browse(exe: str, url: str, *args: str, timeout: int = 60) -> str:
    with tempfile.TemporaryDirectory() as profile:
        cmd = [exe, *FLAGS, f"--user-data-dir={profile}", *args, url]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        return out.stdout


def main(argv: list[str]) -> int:
    root = Path(argv[0] if argv else Path(__file__).parent / "_build" / "html").resolve()
    shots = root.parent / "screenshots"
    shots.mkdir(exist_ok=True)
    errors, math_pages = check_links(root)
    pages = sorted(p for p in root.rglob("*.html") if "_static" not in p.parts)
    print(f"{len(pages)} pages; {len(errors)} broken links or images; "
          f"{len(math_pages)} pages with math")

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args, **kwargs):  # noqa: D102
            pass

    handler = functools.partial(Quiet, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    exe = _chromium()
    try:
        import urllib.request

        for page in pages:
            rel = page.relative_to(root).as_posix()
            with urllib.request.urlopen(base + rel, timeout=10) as r:
                if r.status != 200 or b"</html>" not in r.read():
                    errors.append(f"{rel}: HTTP {r.status}")
        print(f"{len(pages)} pages served over HTTP")
        loaded = 0
        browse = sorted(set(math_pages) | {root / r for r in SHOTS if (root / r).exists()})
        for page in browse:
            rel = page.relative_to(root).as_posix()
            dom = _browse(exe, base + rel, "--dump-dom", "--virtual-time-budget=8000")
            if "</html>" not in dom or "<body" not in dom:
                errors.append(f"{rel}: did not load")
                continue
            loaded += 1
            if page in math_pages and "mjx-container" not in dom:
                errors.append(f"{rel}: math on the page but no MathJax output in the DOM")
        print(f"{loaded} of {len(browse)} pages rendered in Chromium; MathJax output checked on "
              f"{len(math_pages)}")
        for rel, name in SHOTS.items():
            if not (root / rel).exists():
                errors.append(f"screenshot: {rel} not built")
                continue
            _browse(exe, base + rel, f"--screenshot={shots / name}", "--window-size=1280,1600",
                    "--virtual-time-budget=8000")
            ok = (shots / name).exists() and (shots / name).stat().st_size > 10000
            print(f"screenshot {shots / name}: {'ok' if ok else 'FAILED'}")
            if not ok:
                errors.append(f"screenshot of {rel} failed")
    finally:
        server.shutdown()
    for e in errors:
        print("FAIL", e)
    print("check_site:", "ok" if not errors else f"{len(errors)} problem(s)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
