"""``symdesign check`` on a described plant: the command's path up to the comparison.

Until the symbolic loop design of described plants is derived, ``design()`` refuses them
(tests/cli/test_plant_cli.py); here a stand-in symbolic design (the twin's own numbers)
shows that everything after it (the twin, the generic comparison, the output) runs."""

from __future__ import annotations

import copy
import json
import types

from symdesign.cli import main
from symdesign.config import load_config
from symdesign.twin.design import numeric_design
from symdesign.verify import check

PLANT = """[plant]
J = 0.0023
Fc = 0.28
Fv = 0.0176
structure = "two_mass"
J_l = 0.0069
k = 40.0
c = 0.01
Fv_l = 0.0

[design]
loop = "position"
Pv = 40.0
Pp = 8.0
settling_time = 0.5
"""


def test_check_compares_a_described_plant_with_its_twin(tmp_path, monkeypatch, capsys):
    path = tmp_path / "two_mass.toml"
    path.write_text(PLANT)
    twin = numeric_design(load_config(str(path)))
    values = copy.deepcopy(twin)
    values["K"][2] *= 1.0 + 1e-12                     # agreement to 1e-12, not bit for bit
    sym = types.SimpleNamespace(Pv=twin["Pv"], Pp=twin["Pp"], states=twin["states"],
                                sylvester_condition={"tracking": 1.0}, to_dict=lambda: values)
    monkeypatch.setattr(check, "design", lambda cfg: sym)
    assert main(["check", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ok"] and data["quantities"]["states"]["ok"] and data["quantities"]["K"]["difference"] > 0
    values["K"][2] *= 1.001
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr().out
    assert "DISAGREE" in out and [ln.split()[0] for ln in out.splitlines() if "FAIL" in ln] == ["K"]
