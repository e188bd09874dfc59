"""The report's and the notebook's margins of the thesis's four example designs."""

import pytest

from symdesign import design, load_config
from symdesign.designs.margins import robustness
from symdesign.jsonsafe import json_safe
from symdesign.studies.margin_table import EXAMPLE_DESIGNS, example_config, margin_rows
from symdesign.studies.report import report_context


@pytest.mark.parametrize("name", list(EXAMPLE_DESIGNS))
def test_the_overrides_are_the_example_files(name):
    assert example_config(name).to_dict() == load_config(f"examples/{name}.toml").to_dict()


def test_rows_are_the_design_margins():
    rows = margin_rows()
    assert [r["name"] for r in rows] == ["velocity_settling", "velocity_itae", "position_settling",
                                         "position_itae"]
    for r in rows:
        expected = robustness(design(load_config(f"examples/{r['name']}.toml")))
        assert {k: r[k] for k in expected} == expected
        assert r["command"].startswith("symdesign margins ") and r["command"].endswith(" --json")
    assert [r["controller_stable"] for r in rows] == [True, True, True, False]


def test_the_report_carries_the_margins():
    ctx = report_context([], {}, [])
    assert ctx["margins"] == json_safe(margin_rows())
