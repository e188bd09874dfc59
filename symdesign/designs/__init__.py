"""Evaluated designs: numbers from the cached closed forms.

:mod:`~symdesign.designs.evaluate` (one design), :mod:`~symdesign.designs.batch`
(arrays of parameter sets), :mod:`~symdesign.designs.tuning` (automatic ``Pv``/``Pp``),
:mod:`~symdesign.designs.effort` (the effort-limited deadbeat) and
:mod:`~symdesign.designs.pid` (the PID baselines' gain rules).  Nothing here simulates or
generates code: the layers above compose that.
"""
