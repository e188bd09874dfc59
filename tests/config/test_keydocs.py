"""Every configuration key has its line in symdesign.config.keydocs, and no line is stale."""

from __future__ import annotations

import typing
from dataclasses import fields

from symdesign.config import keydocs, schema


def test_every_key_of_the_schema_is_described():
    missing = [f"{table}.{key}" for table, keys in schema.VALID_KEYS.items()
               for key in keys if not keydocs.KEY_DOCS.get(table, {}).get(key, "").strip()]
    assert not missing, f"describe these keys in symdesign/config/keydocs.py: {missing}"


def test_no_description_names_a_key_the_schema_lacks():
    assert set(keydocs.KEY_DOCS) == set(schema.TABLES) == set(keydocs.TABLE_DOCS)
    stale = [f"{table}.{key}" for table, keys in keydocs.KEY_DOCS.items()
             for key in keys if key not in schema.VALID_KEYS[table]]
    assert not stale, f"these keys are described but not in the schema: {stale}"


def test_every_word_valued_key_has_its_vocabulary():
    words = []
    for table, cls in schema.TABLES.items():
        hints = typing.get_type_hints(cls)
        for f in fields(cls):
            if hints[f.name] is str:
                words.append(f"{table}.{f.name}")
    assert words and sorted(words) == sorted(keydocs.KEY_CHOICES)
    for name, choices in keydocs.KEY_CHOICES.items():
        table, key = name.split(".")
        default = schema.TABLES[table].__dataclass_fields__[key].default
        assert choices and all(isinstance(c, str) for c in choices)
        assert isinstance(default, str) is False or default in choices, name
