"""The symbolic side: SymPy only.

Symbols and named intermediates, the entire functions that keep the closed forms valid
at repeated poles, the specs, pole placement, the hierarchical loops, the ZOH
discretization, the reference internal models, the Diophantine solution of the deadbeat
controller, and the derivation pipeline with its cache.  :mod:`~symdesign.symbolic.plants`
holds the plant models (rigid body and friction, LuGre).

Nothing here imports the evaluated designs, the twin, the simulator, the sweeps, the
studies, the command line or the code generator (a test checks it).
"""
