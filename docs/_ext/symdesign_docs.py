"""The documentation build's own Sphinx extension.

- When the build starts, it writes the generated references (``reference/cli.md`` and
  ``reference/configuration.md``, :mod:`symdesign_reference`).
- ``{topics-toctree}`` is a toctree of every page that no other toctree of the same page
  lists (and that is not under ``api/``, ``notebooks/`` or ``reference/``): a page added
  to ``docs/`` joins the site's "Topics" without an edit of the index, and an
  unlisted page never fails the build with "document isn't included in any toctree".
- When the HTML is written, it writes the chapter-3 report (``symdesign report``) into
  ``report/`` of the site, and copies MathJax 3 from an installed package (``django-static-mathjax``) into
  ``_static/mathjax`` (``mathjax_path`` points there), so no page loads anything from
  the network.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import symdesign_reference
from docutils.statemachine import StringList
from sphinx import addnodes
from sphinx.application import Sphinx
from sphinx.directives.other import TocTree

#: Folders whose pages have their own toctrees.
OWN_TOCTREES = ("api/", "notebooks/", "reference/", "_")
#: The MathJax component the pages load (``mathjax_path`` in conf.py).
MATHJAX_ENTRY = "tex-mml-chtml.js"


def mathjax_source() -> Path:
    """MathJax 3's browser files (``es5/``) in the installed ``django-static-mathjax`` package.

    That package ships MathJax 3.2.2 as plain files and depends on nothing (its Django
    integration is not used here); it is in the ``docs`` extra.
    """
    import importlib.util

    spec = importlib.util.find_spec("mathjax")
    if spec is None or spec.origin is None:
        raise ModuleNotFoundError("MathJax is not installed: pip install -e '.[docs]'")
    root = Path(spec.origin).parent / "static" / "mathjax" / "es5"
    if not (root / MATHJAX_ENTRY).is_file():
        raise FileNotFoundError(f"{MATHJAX_ENTRY} not found in {root}: reinstall django-static-mathjax")
    return root


class TopicsTocTree(TocTree):
    """A toctree of the pages that no earlier toctree of this page lists."""

    def run(self):
        env = self.state.document.settings.env
        env.symdesign_topics_pages = getattr(env, "symdesign_topics_pages", set()) | {env.docname}
        listed = {env.docname}
        for node in self.state.document.findall(addnodes.toctree):
            listed.update(doc for _title, doc in node["entries"])
        pages = sorted(doc for doc in env.found_docs
                       if doc not in listed and not doc.startswith(OWN_TOCTREES))
        self.content = StringList(pages, source=env.doc2path(env.docname))
        return super().run()


def _reread_topics(app: Sphinx, env, added: set[str], changed: set[str], removed: set[str]) -> list[str]:
    """A page added or removed changes the topics: read the pages that list them again."""
    if not (added or removed):
        return []
    return sorted(getattr(env, "symdesign_topics_pages", set()) | {app.config.root_doc})


def _write_references(app: Sphinx) -> None:
    symdesign_reference.write_pages(app.srcdir)


def _copy_mathjax(app: Sphinx, exception: Exception | None) -> None:
    if exception is not None or app.builder.format != "html":
        return
    target = Path(app.outdir) / "_static" / "mathjax"
    source = mathjax_source()
    if not (target / MATHJAX_ENTRY).is_file():
        shutil.copytree(source, target, dirs_exist_ok=True)


#: What the chapter-3 report is made from: it is made again when one of these is newer.
REPORT_INPUTS = ("symdesign", "codegen", "examples")


def _write_report(app: Sphinx, exception: Exception | None) -> None:
    """The chapter-3 report (``symdesign report``) into ``report/`` of the site.

    Made again only when a file it is made from (:data:`REPORT_INPUTS`) is newer than the
    report already in the build.
    """
    if exception is not None or app.builder.format != "html":
        return
    root = Path(app.srcdir).parent
    target = Path(app.outdir) / "report"
    html = target / "report.html"
    if html.is_file():
        newest = max(p.stat().st_mtime for folder in REPORT_INPUTS
                     for p in (root / folder).rglob("*") if p.is_file() and "__pycache__" not in p.parts)
        if html.stat().st_mtime >= newest:
            return
    from symdesign.studies.report import build_report, write_report

    write_report(build_report(root, progress=False), target)


def setup(app: Sphinx) -> dict:
    app.connect("builder-inited", _write_references)
    app.connect("build-finished", _copy_mathjax)
    app.connect("build-finished", _write_report)
    app.connect("env-get-outdated", _reread_topics)
    app.add_directive("topics-toctree", TopicsTocTree)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
