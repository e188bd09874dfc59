"""The symbolic side: SymPy only.

Symbols and named intermediates, the entire functions that keep the closed forms valid
at repeated poles, the specs, pole placement, the hierarchical loops, the ZOH
discretization, the reference internal models, the Diophantine solution of the deadbeat
controller, and the derivation pipeline (:mod:`~symdesign.symbolic.derivation`) with its
cache (:mod:`~symdesign.symbolic.cache`).  :mod:`~symdesign.symbolic.plants` holds the
plant models (rigid body and friction, LuGre).

Two modules import no SymPy, so that evaluating a cached derivation never loads it:
:mod:`~symdesign.symbolic.cache` (the cache and :class:`~symdesign.symbolic.cache.Derivation`)
and :mod:`~symdesign.symbolic.numeric` (the numerics of the entire functions); the
numeric helpers of :mod:`~symdesign.symbolic.diophantine` import SymPy only where they
build symbolic matrices.

Nothing here imports the evaluated designs, the twin, the simulator, the sweeps, the
studies, the command line or the code generator (a test checks it).
"""
