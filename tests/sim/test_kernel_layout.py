"""The kernel's state records: every field index of a record is used once, 0 .. size - 1."""

from __future__ import annotations

import ast
import inspect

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


def _stage_tuples() -> list[tuple[str, list[str], list[str]]]:
    """Return (stage, names packed in ``advance``, names the stage unpacks) for every stage taking its arrays
    as one tuple (``<stage>_arrays`` built in ``advance``, unpacked from its ``arrays`` parameter)."""
    tree = ast.parse(inspect.getsource(K))
    funcs = {f.name: f for f in tree.body if isinstance(f, ast.FunctionDef)}
    packed = {
        node.targets[0].id: [e.id for e in node.value.elts]
        for node in ast.walk(funcs["advance"])
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Tuple) and node.targets[0].id.endswith("_arrays")
    }
    out = []
    for var, names in packed.items():
        stage = funcs["_" + var.removesuffix("_arrays")]
        unpack = next(n for n in stage.body if isinstance(n, ast.Assign) and getattr(n.value, "id", None) == "arrays")
        out.append((stage.name, names, [e.id for e in unpack.targets[0].elts]))
    return out


def test_every_stage_unpacks_its_tuple_in_the_order_advance_packs_it() -> None:
    tuples = _stage_tuples()
    assert {stage for stage, _, _ in tuples} == {"_lane_changes", "_accelerations", "_integrate", "_arrivals"}
    for stage, packed, unpacked in tuples:
        # a swap of two arrays of one type would compile and run: the names must match one for one
        assert unpacked == packed, f"{stage} unpacks {unpacked}, advance packs {packed}"
