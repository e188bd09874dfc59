"""[true_plant]: the simulated plant apart from the design's [plant]."""

from dataclasses import replace

import pytest

from symdesign import load_config
from symdesign.config import config_from_dict
from symdesign.errors import ConfigError, ParameterError

BASE = {"plant": {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176}, "design": {"loop": "velocity"}}


def cfg_with(true, plant=None, **tables):
    data = {**BASE, **tables, "true_plant": true}
    if plant is not None:
        data["plant"] = plant
    return config_from_dict(data)


def test_true_plant_overrides_only_its_keys_and_the_design_keeps_the_plant():
    cfg = cfg_with({"Fc": 0.224, "J": 0.003})
    assert cfg.plant.Fc == 0.28 and cfg.plant.J == 0.0023
    assert (cfg.simulated_plant.Fc, cfg.simulated_plant.J, cfg.simulated_plant.Fv) == (0.224, 0.003, 0.0176)
    sim = cfg.simulated()
    assert sim.plant == cfg.simulated_plant and sim.true_plant is None
    assert config_from_dict(BASE).simulated() == config_from_dict(BASE)
    # The design's numbers are [plant]'s.
    assert cfg.numbers() == config_from_dict(BASE).numbers()


def test_true_plant_changes_the_friction_law_and_inherits_only_what_it_uses():
    cfg = cfg_with({"model": "stribeck", "Fs": 0.35, "vs": 0.1})
    assert cfg.simulated_plant.friction_law == "stribeck" and cfg.plant.friction_law == "coulomb"
    stribeck = {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "model": "stribeck", "Fs": 0.35, "vs": 0.1}
    back = cfg_with({"model": "coulomb"}, plant=stribeck)
    assert back.simulated_plant.Fs is None and back.plant.Fs == 0.35
    assert cfg_with({"Fc": 0.3}, plant=stribeck).simulated_plant.Fs == 0.35


def test_round_trip_through_to_dict():
    cfg = cfg_with({"Fc": 0.224})
    assert config_from_dict(cfg.to_dict()) == cfg
    assert "true_plant" not in config_from_dict(BASE).to_dict()


@pytest.mark.parametrize(("true", "err", "words"), [
    ({"Fx": 1.0}, ConfigError, "unknown key true_plant.Fx"),
    ({"Fc": -0.1}, ParameterError, "true_plant.Fc = -0.1"),
    ({"J": 0}, ParameterError, "true_plant.J"),
    ({"model": "viscous"}, ConfigError, "true_plant.model"),
    ({"model": "stribeck"}, ConfigError, "true_plant.Fs is missing"),
    ({"Fs": 0.3}, ConfigError, "true_plant.Fs is not used"),
    ({"Fc": "big"}, ConfigError, "true_plant.Fc"),
])
def test_bad_true_plant_is_one_typed_error_naming_the_key(true, err, words):
    with pytest.raises(err) as info:
        cfg_with(true)
    assert words in str(info.value) and "\n" not in str(info.value)


def test_override_on_the_command_line_form():
    cfg = load_config("examples/velocity_settling.toml", ["true_plant.Fc=0.224"])
    assert cfg.simulated_plant.Fc == 0.224 and cfg.plant.Fc == 0.28


def test_the_generated_controller_ignores_the_true_plant():
    from symdesign.codegen.render import render_files
    from symdesign.codegen.spec import controller_spec
    from symdesign.designs.evaluate import design
    base = load_config("examples/velocity_settling.toml")
    cfg = replace(base, true_plant=replace(base.plant, Fc=0.1))
    assert (render_files(controller_spec(design(cfg), name="v"))
            == render_files(controller_spec(design(base), name="v")))


TWO_MASS = {"structure": "two_mass", "J_l": 0.0069, "k": 40.0, "c": 0.01, "Fv_l": 0.0}


def test_true_plant_names_a_structure_with_its_parameters():
    cfg = cfg_with(dict(TWO_MASS))
    sim = cfg.simulated_plant
    assert cfg.plant.is_rigid and sim.structure == "two_mass" and not sim.is_rigid
    assert sim.parameters == {"J": 0.0023, "Fc": 0.28, "Fv": 0.0176, "J_l": 0.0069, "k": 40.0,
                              "c": 0.01, "Fv_l": 0.0}
    assert config_from_dict(cfg.to_dict()) == cfg
    assert cfg.numbers() == config_from_dict(BASE).numbers()      # the design is [plant]'s


def test_true_plant_inherits_the_structure_of_plant_and_overrides_its_parameters():
    plant = {**BASE["plant"], **TWO_MASS}
    cfg = cfg_with({"k": 80.0}, plant=plant, design={"loop": "position"})
    assert cfg.simulated_plant.structure == "two_mass"
    assert cfg.simulated_plant.parameters["k"] == 80.0 and cfg.plant.parameters["k"] == 40.0
    # Naming a structure replaces [plant]'s: the rigid axis as the true plant.
    assert cfg_with({"structure": "rigid"}, plant=plant,
                    design={"loop": "position"}).simulated_plant.is_rigid


@pytest.mark.parametrize(("true", "words"), [
    ({"structure": "two_mass", "J_l": 0.0069, "k": 40.0, "c": 0.01}, "true_plant.Fv_l is missing"),
    ({**TWO_MASS, "k": -1.0}, "true_plant.k = -1.0 must be >= 0"),
    ({**TWO_MASS, "L": 1.0}, "unknown key true_plant.L"),
    ({"k": 1.0}, "unknown key true_plant.k"),                     # [plant] is rigid
])
def test_bad_true_plant_structure_is_one_error_naming_the_key(true, words):
    with pytest.raises(ConfigError) as info:
        cfg_with(true)
    assert words in str(info.value) and "\n" not in str(info.value)
