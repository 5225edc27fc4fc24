"""Identity columns read back as the text that was written, whatever digits a hash happens to hold."""

from __future__ import annotations

import pandas as pd

from repro.archive import read_table, write_table
from repro.results import Store


def test_numeric_looking_versions_and_keys_read_back_as_text(tmp_path):
    df = pd.DataFrame({"key": ["0123", "1e5"], "solve_key": ["7", "8"], "code_version": ["31020e0716"] * 2,
                       "U": [1.5, 2.5]})
    write_table(tmp_path / "t.csv", df)
    back, _ = read_table(tmp_path / "t.csv", "rerun")
    assert list(back.code_version) == ["31020e0716", "31020e0716"]  # not inf
    assert list(back.key) == ["0123", "1e5"] and list(back.solve_key) == ["7", "8"]
    assert back.U.dtype.kind == "f"


def test_store_keeps_a_numeric_looking_code_version(tmp_path):
    store = Store(tmp_path / "ci", tier="ci")
    store.put({"key": "fem-a-ci+0-31020e0716", "solver": "fem", "state": "planar", "level": 0,
               "code_version": "31020e0716", "U": -1.0})
    again = Store(tmp_path / "ci", tier="ci")
    assert again.observations().code_version.tolist() == ["31020e0716"]
    assert again.get("fem-a-ci+0-31020e0716")["code_version"] == "31020e0716"
