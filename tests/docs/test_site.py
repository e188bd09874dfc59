"""The built documentation site, opened in headless Chromium as a reader would open it.

The session's build (``built_site`` in tests/conftest.py) is served on 127.0.0.1 and four
pages are opened (the index, a notebook of equations, a notebook of figures and the
configuration reference) in Debian's Chromium (``/usr/bin/chromium``, installed by
``make setup-chromium``, a step of ``make test``), driven by Playwright with ``executable_path`` (Playwright's own
browser download is never used). Any request that leaves 127.0.0.1 is aborted and fails
the test: the site must render offline. On each page: MathJax rendered every formula
(``mjx-container`` elements, no raw TeX or ``$$`` left), every image loaded (natural
width > 0), and every internal link resolves to a file of the build and, with a
fragment, to an element of that page. Full-page screenshots are saved to
``docs/_build/screenshots/``.
"""

from __future__ import annotations

import functools
import http.server
import re
import threading
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

CHROMIUM = Path("/usr/bin/chromium")
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
#: The pages opened, and whether each must show math and figures: the index, the
#: notebook of rendered equations, the notebook of figures, the configuration reference.
PAGES = {
    "index": ("index.html", True, False),
    "notebook-equations": ("notebooks/01_velocity_loop.html", True, False),
    "notebook-figures": ("notebooks/04_four_cases.html", False, True),
    "configuration": ("reference/configuration.html", True, False),
}

#: Run in the page once MathJax has typeset it: what the test checks, as plain data.
PROBE = """async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) { await MathJax.startup.promise; }
  const imgs = [...document.images];
  await Promise.all(imgs.map(i => i.complete ? null : new Promise(r => { i.onload = i.onerror = r; })));
  const math = [...document.querySelectorAll('.math')];
  const prose = document.body.cloneNode(true);
  prose.querySelectorAll('pre, code, script, style, mjx-container').forEach(e => e.remove());
  return {
    mathjax: !!(window.MathJax && MathJax.version),
    mjx: document.querySelectorAll('mjx-container').length,
    math: math.length,
    unrendered: math.filter(m => !m.querySelector('mjx-container')).map(m => m.textContent.slice(0, 80)),
    rawDollars: (prose.textContent.match(/\\$\\$/g) || []).length,
    rawTex: (prose.textContent.match(/\\\\(\\(|\\[|displaystyle|frac)/g) || []).length,
    images: imgs.map(i => ({src: i.currentSrc || i.src, width: i.naturalWidth})),
    links: [...document.querySelectorAll('a[href]')].map(a => a.href),
  };
}"""


@pytest.fixture(scope="module")
def server(built_site):
    """The built site over HTTP on 127.0.0.1 (a free port), for the module's tests."""
    handler = functools.partial(_QuietHandler, directory=str(built_site.html))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()
    httpd.server_close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002  (http.server's signature)
        pass


@pytest.fixture(scope="module")
def browser():
    """Headless Debian Chromium under Playwright."""
    assert CHROMIUM.is_file(), f"{CHROMIUM} is missing: make setup-chromium installs Debian's chromium"
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=FLAGS)
        yield b
        b.close()


def _resolve(built: Path, base: str, href: str) -> tuple[Path | None, str]:
    """The build's file an internal link points to, and its fragment; None for external links."""
    if not href.startswith(base):
        return None, ""
    parts = urlsplit(href)
    rel = unquote(parts.path[len(urlsplit(base).path):])
    target = built / rel
    if target.is_dir() or rel == "":
        target = target / "index.html"
    return target, unquote(parts.fragment)


@pytest.mark.parametrize("name", PAGES)
def test_page_renders_offline(name, built_site, server, browser):
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    outside = []

    def route(r):
        if r.request.url.startswith(server):
            return r.continue_()
        outside.append(r.request.url)
        return r.abort()

    page.route("**/*", route)
    errors = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    path, needs_math, needs_images = PAGES[name]
    response = page.goto(server + path, wait_until="load")
    assert response is not None and response.ok, f"{path}: HTTP {response and response.status}"
    got = page.evaluate(PROBE)
    shots = built_site.html.parent / "screenshots"
    shots.mkdir(exist_ok=True)
    page.screenshot(path=str(shots / f"{name}.png"), full_page=True)
    page.close()

    assert not outside, f"{name}: requests that left the machine: {outside}"
    assert not errors, f"{name}: JavaScript errors: {errors}"
    # Math: MathJax loaded from the build, every formula typeset, no raw TeX left.
    if needs_math:
        assert got["mathjax"], f"{name}: MathJax did not load"
        assert got["math"] > 0 and got["mjx"] >= got["math"], got
    assert not got["unrendered"], f"{name}: formulas left as TeX: {got['unrendered']}"
    assert got["rawDollars"] == 0 and got["rawTex"] == 0, f"{name}: raw TeX in the text: {got}"
    # Images: every one loaded.
    broken = [i["src"] for i in got["images"] if i["width"] <= 0]
    assert not broken, f"{name}: images that did not load: {broken}"
    if needs_images:
        assert len(got["images"]) >= 1, f"{name}: the page shows no figure"
    # Internal links: each to a file of the build, and a fragment to an id on that page.
    bad = []
    for href in got["links"]:
        target, fragment = _resolve(built_site.html, server, href)
        if target is None:
            continue
        if not target.is_file():
            bad.append(href)
        elif fragment and not re.search(rf'id="{re.escape(fragment)}"', target.read_text(encoding="utf-8")):
            bad.append(href)
    assert not bad, f"{name}: broken internal links: {bad}"
    assert (shots / f"{name}.png").stat().st_size > 10_000


def test_the_build_copied_mathjax_and_loads_nothing_remote(built_site):
    index = (built_site.html / "index.html").read_text(encoding="utf-8")
    assert "_static/mathjax/tex-mml-chtml.js" in index
    assert (built_site.html / "_static" / "mathjax" / "tex-mml-chtml.js").is_file()
    for page in built_site.html.rglob("*.html"):
        text = page.read_text(encoding="utf-8")
        remote = re.findall(r'<(?:script|link)[^>]+(?:src|href)="(https?://[^"]+)"', text)
        assert not remote, f"{page.relative_to(built_site.html)} loads {remote}"
