"""The kernel's state records: every field index of a record is used once, 0 .. size - 1."""

from __future__ import annotations

import pytest

from evcorridor.sim import kernel as K

# record prefix -> its size constant (None: the record has no size constant)
RECORDS = {"F_": "NF", "I_": "NI", "SF_": "NSF", "SI_": "NSI", "JF_": "NJF", "TR_": "NTR", "G_": None, "TS_": None}


@pytest.mark.parametrize("prefix", RECORDS)
def test_record_fields_are_exactly_0_to_size(prefix: str) -> None:
    fields = {name: value for name, value in vars(K).items() if name.startswith(prefix) and isinstance(value, int)}
    values = sorted(fields.values())
    assert values == list(range(len(values))), f"{prefix}* fields share or skip an index: {fields}"
    if RECORDS[prefix]:
        assert getattr(K, RECORDS[prefix]) == len(values)
