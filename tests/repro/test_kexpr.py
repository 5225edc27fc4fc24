import pytest

from repro.kexpr import KExprError, matches
from repro.run import select


@pytest.mark.parametrize("expr,name,expected", [
    ("threshold", "fem-threshold_eps_c", True),
    ("fem and threshold", "dmesh-threshold_eps_c", False),
    ("not dmesh", "fem-tft_slaving", True),
    ("(plane or tft) and not slaving", "fem-tft_slaving", False),
    ("PLANE", "fem-plane_x", True),
])
def test_matches(expr, name, expected):
    assert matches(expr, name) is expected


@pytest.mark.parametrize("expr", ["(a", "a and", "and a", "a b"])
def test_malformed(expr):
    with pytest.raises(KExprError):
        matches(expr, "x")


def test_select_pairs():
    pairs = select("threshold_eps_c and fem")
    assert [(c.id, s) for c, s in pairs] == [("threshold_eps_c", "fem")]
