"""What each configuration key means: one line per key of every table of the schema.

The documentation's configuration reference is generated from the schema
(:data:`~symdesign.config.schema.TABLES`: keys, types, defaults), the vocabularies
(:mod:`symdesign.config.vocabulary`: the words a key may take) and the lines here.
``tests/config/test_keydocs.py`` fails when a key of the schema has no line here, when a
line names a key the schema does not have, or when a word-valued key has no vocabulary,
so the reference cannot fall behind the code.

Examples
--------
>>> KEY_DOCS["plant"]["J"]
'inertia of the axis (kg m^2 or kg), > 0'
>>> KEY_CHOICES["design.loop"]
('velocity', 'position')
"""

from __future__ import annotations

from symdesign.config.plant_description import DESCRIPTION_KEYS
from symdesign.config.vocabulary import (
    CONTROLLERS,
    DEADBEAT_MODELS,
    DESIGN_FRICTION_MODELS,
    ESTIMATORS,
    FEEDFORWARDS,
    FF_SHAPES,
    LOOPS,
    METHODS,
    PLANT_FRICTION_LAWS,
    PRECISIONS,
    REALIZATIONS,
    REFERENCE_KINDS,
    SETTLING_RULES,
)

__all__ = ["KEY_DOCS", "KEY_CHOICES", "TABLE_DOCS"]

#: What each TOML table is for.
TABLE_DOCS: dict[str, str] = {
    "plant": "The axis $J \\ddot q = u + d - F(\\dot q)$: its inertia $J$, its friction force $F$, "
             "and the true plant the simulator integrates; or, with structure, another plant "
             "described by its equations of motion (docs/plants.md).",
    "design": "The structure of the design (loop, design model, method, controller) and its specs.",
    "reference": "The reference the deadbeat controller is designed to track.",
    "limits": "Optional saturation of the motor force and the command in the generated controller.",
    "compensation": "Optional friction compensation in the generated digital inner loop.",
    "codegen": "How the generated controllers store and compute their numbers.",
    "true_plant": "The plant the simulations run when it differs from the design's [plant]: "
                  "any key of [plant], overriding it.",
}

#: One line per key: what it means, its unit and its valid range.
KEY_DOCS: dict[str, dict[str, str]] = {
    "plant": {
        "J": "inertia of the axis (kg m^2 or kg), > 0",
        "Fc": "Coulomb friction force, >= 0",
        "Fv": "viscous friction coefficient, >= 0",
        "model": "the simulated true plant's friction law; only the simulator reads it",
        "Fs": "static (breakaway) friction, >= Fc; stribeck and lugre true plants only",
        "vs": "Stribeck velocity, > 0; stribeck and lugre true plants only",
        "sigma0": "bristle stiffness, > 0; dahl and lugre true plants, and the lugre design model",
        "sigma1": "bristle damping, >= 0; lugre true plant and the lugre design model",
        "structure": "the plant's equations of motion: a built-in structure (\"rigid\", the default, "
                     "the axis every loop design is derived for; \"two_mass\"; \"rigid_current\") "
                     "or \"custom\" (the equations "
                     "below; the default when equations is given); a structure's parameters are "
                     "further keys of [plant] (docs/plants.md)",
        "equations": "custom plant: its equations of motion, a list of 'lhs = rhs' strings in "
                     "states, the input and parameters, with diff(x, t, n) and friction(v)",
        "states": "custom plant: the names of its first-order state, in order",
        "input": "custom plant: the name of its input (the force or voltage it is driven by)",
        "outputs": "custom plant: its measured outputs, states or expressions of states",
        "signs": "custom plant: a table parameter = positive, nonnegative or real (the "
                 "default), the sign its value must have and the derivation assumes",
    },
    "design": {
        "loop": "which loop is designed: the velocity loop or the position loop (required)",
        "friction": "design model whose linearization the gains are placed on: omit (Fv v), "
                    "tanh (Fc tanh(lam v) + Fv v) or lugre (LuGre at rest, position loop only)",
        "lam": "tanh smoothing of the Coulomb friction, > 0 with friction = tanh",
        "method": "how the specs become poles: settling time and overshoot, or the ITAE table",
        "settling_rule": "how Ts becomes wn: exact (the placed poles settle, 2 % band, in Ts; "
                         "default) or thesis (the thesis's envelope formula, as published)",
        "settling_time": "settling-time spec Ts in seconds, > 0",
        "overshoot": "overshoot spec PO in percent, in (0, 100)",
        "sample_time": "outer sample time T in seconds, > 0",
        "controller": "pole placement with the deadbeat outer loop, or pole placement alone",
        "Pv": "integral gain of the velocity loop, > 0; left out: chosen automatically",
        "Pp": "position gain of the position loop, > 0; left out: chosen automatically",
        "deadbeat_model": "which linear model forms Tf for the deadbeat design: the design model, "
                          "or the viscous part only with the design model's gains",
        "tracking_degrees": "[deg N1, deg Q1] of the tracking Diophantine equation; default minimal",
        "feedback_degrees": "[deg N2, deg Dc] of the feedback Diophantine equation; default minimal",
        "inner_sample_time": "sample time Ti of the generated digital inner loop, dividing "
                             "sample_time; default sample_time / 20",
        "peak_command": "effort-limited deadbeat: the largest |c| allowed on the linear model",
        "peak_force": "effort-limited deadbeat: the largest |u| allowed on the linear model",
        "max_extra_degree": "how far the effort search raises the tracking degrees; default 4",
        "pole_ratio": "described plants, method = settling: the further placed poles sit at "
                      "pole_ratio * wn, a number > 1; default 5.0 (the rigid axis ignores it)",
    },
    "reference": {
        "kind": "step (A), ramp (A t) or sine (A sin(omega t))",
        "amplitude": "the amplitude A",
        "omega": "angular frequency of the sine in rad/s, > 0",
        "round_digits": "round Dr and Nr to this many significant digits: only to reproduce "
                        "the thesis's rounding of the sine's internal model",
    },
    "limits": {
        "u_max": "bound on |u|, the motor force, with conditional-integration anti-windup, > 0",
        "c_max": "bound on |c|, the outer loop's command, > 0",
    },
    "compensation": {
        "feedforward": "Coulomb feedforward: none, from the inner loop's velocity demand "
                       "(reference), from the measured velocity (measured) or from the "
                       "reference motion's own velocity (trajectory)",
        "shape": "shape of the feedforward: sgn(x), or tanh(lam x) with the design's lam",
        "deadzone": "velocity (rad/s) below which the measured feedforward is zero; "
                    "required with feedforward = measured, not allowed otherwise",
        "estimator": "none, a disturbance observer, or an adaptive Coulomb estimate "
                     "(adaptive needs a feedforward)",
        "observer_bandwidth": "observer bandwidth in rad/s, in (0, pi/Ti]; observer only; default 2000",
        "adaptation_gain": "adaptation gain in 1/s, > 0; adaptive only; default 50",
        "lead": "inner samples the reference velocity is read ahead; feedforward = trajectory "
                "only; default 0",
    },
    "codegen": {
        "precision": "the number type of the generated code: double, or float (the Python "
                     "module then rounds every operation to float32)",
        "realization": "the outer law's form: direct (coefficients in q^-1) or delta "
                       "(numerators in differences 1 - q, which do not cancel as T shrinks)",
        "retune": "true: the coefficients live in the controller's state and set_parameters "
                  "re-evaluates them from the closed forms for new J, Fc, Fv (default false)",
    },
}
KEY_DOCS["true_plant"] = {key: "overrides [plant] " + key + " in the simulations"
                          for key in KEY_DOCS["plant"]}
KEY_DOCS["true_plant"].update({key: "the simulated plant's " + key + " (docs/plants.md), with its "
                               "parameters as further keys, exactly as in [plant]; absent: "
                               "[plant]'s structure and parameters"
                               for key in ("structure", *DESCRIPTION_KEYS)})

#: The words a word-valued key may take, by ``table.key``.
KEY_CHOICES: dict[str, tuple[str, ...]] = {
    "plant.model": PLANT_FRICTION_LAWS,
    "design.loop": LOOPS,
    "design.friction": DESIGN_FRICTION_MODELS,
    "design.method": METHODS,
    "design.settling_rule": SETTLING_RULES,
    "design.controller": CONTROLLERS,
    "design.deadbeat_model": DEADBEAT_MODELS,
    "reference.kind": REFERENCE_KINDS,
    "compensation.feedforward": FEEDFORWARDS,
    "compensation.shape": FF_SHAPES,
    "compensation.estimator": ESTIMATORS,
    "codegen.precision": PRECISIONS,
    "codegen.realization": REALIZATIONS,
    "true_plant.model": PLANT_FRICTION_LAWS,
}
