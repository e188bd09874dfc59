"""Code generation (installed as ``symdesign.codegen``): plain spec -> context -> templates -> files.

One backend per target language (:mod:`~symdesign.codegen.python`,
:mod:`~symdesign.codegen.c`), each with its templates; the spec is the plain-data seam
between an evaluated design and the templates.
"""
