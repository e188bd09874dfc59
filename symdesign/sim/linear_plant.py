"""The numeric plant of a description: ``x' = A x + B u + E f + G d``.

A plant described as data (docs/plants.md) is linear apart from its friction: with the
``friction(...)`` terms left out (the ``omit`` model) its equations solved for the
highest derivatives are ``x' = A x + B u``.  Each state ``s`` that carries a
``friction(s)`` term is a friction *site*; ``f_s`` is that term's value (the Coulomb
force ``Fc sgn(s)`` while slipping, whatever holds ``s' = 0`` while sticking) and the
column ``E[:, s]`` is how it enters the state's rate.  The disturbance ``d`` is a force on
the body of the loop's velocity ``v``: where ``friction(v)`` acts, with the opposite sign
(``G = -E[:, v]``), so on the rigid axis ``J v' = u + d - Fv v - f``.

:func:`linear_plant` reads ``A, B, E, G`` once per description from its SymPy system
(:func:`~symdesign.symbolic.plants.description.parse_description` under the ``sgn``
model, each ``sgn(s)`` replaced by a free symbol) and once per parameter values their
numbers; a description whose friction-free part is not linear in the states and the
input (a pendulum's ``sin(q)``), or whose friction enters other than as an additive
force, is refused with :class:`~symdesign.errors.ConfigError`.

Examples
--------
>>> from symdesign.config import config_from_dict
>>> cfg = config_from_dict({"plant": {"J": 0.5, "Fc": 0.3, "Fv": 0.1, "structure": "two_mass",
...                                   "J_l": 1.5, "k": 40.0, "c": 0.2, "Fv_l": 0.0},
...                         "design": {"loop": "position"}})
>>> lp = linear_plant(cfg.plant)
>>> lp.states, lp.sites, lp.E[:, 0].tolist(), lp.G.tolist()
(('q', 'v', 'q_l', 'v_l'), ('v',), [0.0, -2.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0])
>>> lp.A[1].tolist(), lp.B.tolist()
([-80.0, -0.6000000000000001, 80.0, 0.4], [0.0, 2.0, 0.0, 0.0])
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from symdesign.config import Plant
from symdesign.config.plant_description import PlantDescription
from symdesign.errors import ConfigError

__all__ = ["LinearPlant", "linear_plant", "DISTURBANCE_SITE"]

#: The state whose body the disturbance force acts on: the loop's velocity.
DISTURBANCE_SITE = "v"


@dataclass(frozen=True)
class LinearPlant:
    """``x' = A x + B u + E f + G d`` in numbers, with the names of its states and sites.

    Attributes
    ----------
    states : tuple of str
        The description's states, in its order (the order of ``x``).
    input : str
        The input's name.
    sites : tuple of str
        The states carrying ``friction(...)`` (the columns of ``E``), in state order.
    A, B, E : numpy.ndarray
        ``(n, n)``, ``(n,)`` and ``(n, len(sites))``.
    G : numpy.ndarray or None
        ``(n,)``, the disturbance's column; ``None`` when ``v`` carries no friction
        (the plant then takes no disturbance).
    Fc : float
        The Coulomb force every site shares.
    """

    states: tuple[str, ...]
    input: str
    sites: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    G: np.ndarray | None
    Fc: float

    @property
    def n(self) -> int:
        """The number of states."""
        return len(self.states)

    def index(self, name: str) -> int:
        """The position of state ``name`` in ``x``.

        Raises
        ------
        ConfigError
            The plant has no such state (the message names those it has).
        """
        try:
            return self.states.index(name)
        except ValueError:
            raise ConfigError(f"the plant has no state {name!r}; its states are "
                              + ", ".join(self.states)) from None

    @property
    def site_index(self) -> tuple[int, ...]:
        """The position in ``x`` of each site's state."""
        return tuple(self.states.index(s) for s in self.sites)


def linear_plant(plant: Plant) -> LinearPlant:
    """The numeric plant of ``plant`` (its description at its parameter values), made
    once per description and values.

    Raises
    ------
    ConfigError
        The description's friction-free part is not linear in its states and input, a
        ``friction(...)`` term does not enter as an additive force, or a site's friction
        does not oppose its own state's motion (sticking could not hold it).
    """
    desc = plant.description
    values = tuple((name, float(value)) for name, value in plant.parameters.items())
    return _numeric(desc, values)


@functools.lru_cache(maxsize=64)
def _numeric(desc: PlantDescription, values: tuple[tuple[str, float], ...]) -> LinearPlant:
    states, inp, sites, names, fn = _symbolic(desc)
    numbers = dict(values)
    A, B, E = (np.array(m, dtype=float) for m in fn(*(numbers[p] for p in names)))
    B = B.reshape(-1)
    E = E.reshape(len(states), len(sites))
    for j, s in enumerate(sites):
        i = states.index(s)
        if not E[i, j] < 0.0:
            raise ConfigError(f"{desc.name}: friction({s}) enters diff({s}, t) with the coefficient "
                              f"{-E[i, j]:g} (as -coefficient * friction({s})); it must be positive "
                              "so that the friction opposes the motion of " + s)
    G = 0.0 - E[:, sites.index(DISTURBANCE_SITE)] if DISTURBANCE_SITE in sites else None
    for a in (A, B, E) + (() if G is None else (G,)):
        a.setflags(write=False)
    return LinearPlant(states=states, input=inp, sites=sites, A=A, B=B, E=E, G=G,
                       Fc=float(numbers["Fc"]))


@functools.lru_cache(maxsize=16)
def _symbolic(desc: PlantDescription):
    """``A, B, E`` of ``desc`` as one numeric function of its parameters, with the names."""
    import sympy as sp

    from symdesign.symbolic.plants.description import parse_description
    system = parse_description(desc, "sgn")
    states = tuple(desc.states)
    x = list(system.x)[: len(states)]
    sites = tuple(desc.friction_states)
    marks = [sp.Dummy(f"sgn_{s}") for s in sites]
    sym = {s.name: s for s in x}
    f = system.f[: len(states), 0].xreplace({sp.sign(sym[s]): m for s, m in zip(sites, marks)})
    Fc = system.parameters["Fc"]
    u = system.u
    A = f.jacobian(x)
    B = f.jacobian([u])
    S = f.jacobian(marks) if marks else sp.zeros(len(states), 0)
    free = set(x) | {u} | set(marks)
    for what, m in (("the states", A), ("the input", B), ("friction", S)):
        bad = [e for e in m if e.free_symbols & free]
        if bad:
            raise ConfigError(f"{desc.name}: the equations are not linear in {what} apart from "
                              f"friction (for example {bad[0]}); the exact simulator runs plants "
                              "that are linear but for their friction(...) terms")
    rest = f - A * sp.Matrix(x) - B * u
    if marks:
        rest -= S * sp.Matrix(marks)
    rest = rest.applyfunc(sp.cancel)
    if any(e != 0 for e in rest):
        raise ConfigError(f"{desc.name}: the equations have a constant term {list(rest)} at rest; "
                          "the exact simulator runs plants whose rest point is an equilibrium")
    E = (S / Fc).applyfunc(sp.cancel) if marks else S
    if any(e.has(Fc) for e in E):
        raise ConfigError(f"{desc.name}: friction(...) does not enter the equations as a force "
                          "proportional to Fc; write it as an additive term such as '- friction(v)'")
    names = tuple(desc.parameters)
    args = [system.parameters.get(p, sp.Symbol(p)) for p in names]
    fn = sp.lambdify(args, [A, B, E], modules="numpy")
    return states, desc.input, sites, names, fn
