"""[plant] structure and custom equations: parsing, checks on the text, round trips."""

from __future__ import annotations

import pytest

from symdesign.config import config_from_dict, load_config
from symdesign.config.equation_text import read_side, split_equation
from symdesign.config.plant_description import BUILTIN_STRUCTURES, STRUCTURES, builtin
from symdesign.errors import ConfigError, ParameterError

RIGID = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}
TWO_MASS = {**RIGID, "structure": "two_mass", "J_l": 0.0069, "k": 40.0, "c": 0.01, "Fv_l": 0.0}
CUSTOM = {**RIGID, "equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - Fv*v - kk*q - friction(v)"],
          "states": ["q", "v"], "input": "u", "outputs": ["q"], "kk": 4.0, "signs": {"kk": "positive"}}


def cfg(plant, **design):
    return config_from_dict({"plant": plant, "design": {"loop": "position", **design}})


def test_every_builtin_is_one_shipped_file_with_documented_parameters():
    assert BUILTIN_STRUCTURES[0] == "rigid" and set(BUILTIN_STRUCTURES) >= {"two_mass", "rigid_current"}
    assert STRUCTURES[-1] == "custom"
    for name in BUILTIN_STRUCTURES:
        d = builtin(name)
        assert d.name == name and d.summary and d.parameters[:3] == ("J", "Fc", "Fv")
        assert [p for p, _ in d.meanings] == list(d.extra_parameters)


def test_the_rigid_plant_is_unchanged_in_its_data():
    c = cfg(dict(RIGID))
    assert c.plant.is_rigid and c.plant.parameter_values is None
    assert c.to_dict()["plant"] == RIGID                     # no new key in specs or manifests
    assert c.plant.parameters == RIGID
    assert c.structure().key().startswith("position_tanh")


def test_a_builtin_takes_its_parameters_as_keys_and_round_trips():
    c = cfg(dict(TWO_MASS))
    assert c.plant.structure == "two_mass" and not c.plant.is_rigid
    assert c.plant.parameters == {k: float(v) for k, v in TWO_MASS.items() if k != "structure"}
    assert cfg(c.to_dict()["plant"]).plant == c.plant


def test_a_custom_plant_round_trips_and_defaults_to_custom():
    c = cfg(dict(CUSTOM))
    assert c.plant.structure == "custom" and c.plant.description.sign("kk") == "positive"
    again = cfg(c.to_dict()["plant"])
    assert again.plant == c.plant and again.to_dict() == c.to_dict()


def test_a_parameter_can_be_set_on_the_command_line(tmp_path):
    path = tmp_path / "p.toml"
    lines = [f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"' for k, v in TWO_MASS.items()]
    path.write_text("[plant]\n" + "\n".join(lines) + '\n[design]\nloop = "position"\n')
    assert load_config(path, ["plant.k=55"]).plant.parameters["k"] == 55.0


def test_a_non_rigid_plant_keys_its_derivation():
    st = cfg(dict(TWO_MASS)).structure()
    assert st.plant == "two_mass" and st.key().endswith(f"_plant-two_mass-{st.plant_digest[:12]}")


@pytest.mark.parametrize("change, error, match", [
    ({"structure": "three_mass"}, ConfigError, "plant.structure = 'three_mass' is not valid; choose"),
    ({"k": 1.0}, ConfigError, "unknown key plant.k; valid keys of \\[plant\\] are J, Fc, Fv"),
    ({"structure": "two_mass", "J_l": 1.0, "k": 1.0, "c": 0.0}, ConfigError, "plant.Fv_l is missing"),
    ({**TWO_MASS, "k": -1.0}, ParameterError, "plant.k = -1.0 must be >= 0"),
    ({**TWO_MASS, "J_l": 0}, ParameterError, "plant.J_l = 0 must be > 0"),
    ({**TWO_MASS, "states": ["q"]}, ConfigError, "plant.states is only used with plant.structure = 'custom'"),
    ({"structure": "custom"}, ConfigError, "plant.equations is missing"),
])
def test_bad_structures_name_what_is_wrong(change, error, match):
    with pytest.raises(error, match=match):
        cfg({**RIGID, **change})


@pytest.mark.parametrize("change, match", [
    ({"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - b*q"]}, "unknown symbol 'b'; valid symbols are"),
    ({"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = -kk*q - Fv*v"]}, "the input 'u' appears in no equation"),
    ({"states": ["q", "v", "w"]}, "the state 'w' appears in no equation"),
    ({"zz": 1.0}, "plant.zz is a parameter that no equation or output uses"),
    ({"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - kk*q^2"]}, "'\\^' \\(write powers as '\\*\\*'\\)"),
    ({"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u.__class__"]}, "attribute access"),
    ({"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = __import__('os')"]}, "the function '__import__'"),
    ({"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - kk*q*t"]}, "uses t outside diff"),
    ({"equations": ["diff(q, t) = v", "J*diff(q, t, 2) == u - kk*q"]}, "exactly one '='"),
    ({"equations": ["diff(q, t) = v", "J*diff(u, t, 2) = u - kk*q"]}, "differentiates 'u', which is not a state"),
    ({"equations": ["diff(q, t) = v", "J*diff(q, t, 2) = u - kk*q - friction(2*v)"]}, "friction\\(\\) of"),
    ({"outputs": ["u"]}, "uses 'u', which is not a state"),
    ({"states": ["q", "lam"]}, "'lam' is a reserved name"),
    ({"signs": {"kk": "big"}}, "plant.signs.kk = 'big' is not valid; choose one of 'positive'"),
    ({"kk": -1.0}, "plant.kk = -1.0 must be > 0"),
    ({"equations": "diff(q, t) = v"}, "must be a list of 1 to"),
])
def test_bad_equations_are_one_line_naming_what_is_wrong(change, match):
    with pytest.raises(ConfigError, match=match) as err:
        cfg({**CUSTOM, **change})
    assert "\n" not in str(err.value)


def test_the_grammar_reads_names_without_running_anything():
    lhs, rhs = split_equation("J*diff(q, t, 2) = u - friction(v) + sin(q)**2", "e")
    side = read_side(rhs, "e")
    assert side.names == ("q", "u", "v") and side.friction == ("v",)
    assert read_side(lhs, "e").derivatives == (("q", 2),)
    with pytest.raises(ConfigError, match="nested too deeply|not an expression"):
        read_side("(" * 10000 + "q" + ")" * 10000, "e")


def test_the_numeric_twin_designs_a_non_rigid_plant():
    # tests/twin/test_described_twin.py checks the design itself.
    from symdesign.twin.design import numeric_design
    out = numeric_design(cfg(dict(TWO_MASS), Pv=40.0, Pp=8.0, settling_time=0.5))
    assert out["states"] == ("q", "v", "q_l", "v_l") and len(out["K"]) == 4
