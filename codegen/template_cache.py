"""The templates' compiled code, cached on disk: a regeneration does not recompile them.

Jinja compiles each template to Python code on first use in a process, which costs
more than rendering.  :class:`CompiledTemplates` is a :class:`jinja2.BytecodeCache`
that keeps that code in the derivation cache's folder (``jinja-KEY.json``, one file
per template) with the same envelope and checks as the other caches
(:func:`symdesign.symbolic.cache.read_entry`): an entry whose digest, key or format
does not match is discarded with a one-line warning and the template recompiled.  The
entry's source hash covers the Python implementation (``marshal`` is version-specific)
and Jinja's version; Jinja itself rejects code compiled from another template text.

Examples
--------
>>> import jinja2, tempfile
>>> with tempfile.TemporaryDirectory() as tmp:
...     texts = []
...     for run in range(2):                  # compiled, then loaded from the folder
...         env = jinja2.Environment(loader=jinja2.DictLoader({"t": "{{ x }}!"}),
...                                  bytecode_cache=CompiledTemplates(tmp))
...         texts.append(env.get_template("t").render(x=1))
...     files = len(list(Path(tmp).glob("jinja-*.json")))
>>> texts, files
(['1!', '1!'], 1)
"""

from __future__ import annotations

import base64
import binascii
import functools
import sys
from pathlib import Path
from typing import Any

import jinja2
from jinja2.bccache import Bucket, bc_magic

from symdesign.symbolic.cache import cache_dir, read_entry, write_entry

__all__ = ["CompiledTemplates", "code_source"]


@functools.lru_cache(maxsize=1)
def code_source() -> str:
    """What compiled template code depends on besides the template: Python's and Jinja's versions.

    Examples
    --------
    >>> code_source().startswith("jinja2 ")
    True
    """
    return f"jinja2 {jinja2.__version__} {bc_magic.hex()} {sys.implementation.cache_tag} {sys.version}"


def _check(payload: dict[str, Any]) -> str | None:
    if set(payload) != {"checksum", "code"} or not all(isinstance(v, str) for v in payload.values()):
        return "has a payload that is not a template's checksum and code"
    return None


class CompiledTemplates(jinja2.BytecodeCache):
    """A :class:`jinja2.BytecodeCache` in ``folder`` (default: the symdesign cache folder,
    :func:`~symdesign.symbolic.cache.cache_dir`, looked up at each use)."""

    def __init__(self, folder: str | Path | None = None) -> None:
        self.folder = None if folder is None else Path(folder)

    def _path_key(self, bucket: Bucket) -> tuple[Path, str]:
        key = f"jinja-{bucket.key}"
        return (self.folder or cache_dir()) / f"{key}.json", key

    def load_bytecode(self, bucket: Bucket) -> None:
        path, key = self._path_key(bucket)
        payload = read_entry(path, key=key, source=code_source(), check=_check)
        if payload is None or payload["checksum"] != bucket.checksum:
            return                                    # none, bad (warned) or an older template
        try:
            bucket.bytecode_from_string(base64.b64decode(payload["code"], validate=True))
        except (binascii.Error, ValueError):
            bucket.reset()

    def dump_bytecode(self, bucket: Bucket) -> None:
        path, key = self._path_key(bucket)
        code = base64.b64encode(bucket.bytecode_to_string()).decode("ascii")
        write_entry(path, key=key, source=code_source(), payload={"checksum": bucket.checksum, "code": code})
