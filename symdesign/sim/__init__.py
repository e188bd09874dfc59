"""Simulation on the true plant.

The :class:`~symdesign.sim.controller.Controller` protocol and the loaders of generated
controllers (:mod:`~symdesign.sim.loader`), scenarios (:mod:`~symdesign.sim.scenario`),
what both simulators share (:mod:`~symdesign.sim.sampling`), the exact stick-slip
simulator (:mod:`~symdesign.sim.exact`, whose ``simulate`` runs every friction law), the
ODE simulator for dynamic friction (:mod:`~symdesign.sim.ode`) with its friction laws,
trajectories, metrics, figures, and the effort table's true-plant column
(:mod:`~symdesign.sim.true_plant`).
"""
