"""Simulation on the true plant.

The :class:`~symdesign.sim.controller.Controller` protocol and the loaders of
generated controllers, scenarios, the exact stick-slip simulator
(:mod:`~symdesign.sim.exact`), the ODE simulator for dynamic friction
(:mod:`~symdesign.sim.ode`) with its friction laws, trajectories, metrics and figures.
"""
