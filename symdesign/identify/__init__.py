"""Plant parameters from a measured trace (``symdesign identify``): docs/identification.md.

:mod:`~symdesign.identify.trace` reads and checks a recorded trace (``t``, ``u`` and at
least one of ``q``, ``v``); :mod:`~symdesign.identify.estimate` fits ``J``, ``Fc``,
``Fv`` (and the Stribeck or LuGre curve's ``Fs``, ``vs``) by integrating the equation of
motion between samples, with 95 % confidence intervals.  This layer imports numpy,
scipy, :mod:`symdesign.config` and :mod:`symdesign.errors` only (Matplotlib inside
:func:`~symdesign.identify.plot.plot_identification`).
"""
