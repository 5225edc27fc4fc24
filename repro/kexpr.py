"""pytest-style ``-k`` expressions: ``and``, ``or``, ``not``, parentheses, case-insensitive substrings.

``matches("threshold and not dmesh", "fem-threshold_eps_c")`` is True, as ``pytest -k`` would select
``test_claim[fem-threshold_eps_c]``.
"""

from __future__ import annotations

import re

__all__ = ["matches", "KExprError"]

_TOKEN = re.compile(r"\s*(\(|\)|[^\s()]+)")


class KExprError(ValueError):
    """A malformed -k expression."""


def _tokens(expr: str) -> list[str]:
    pos, out = 0, []
    expr = expr.strip()
    while pos < len(expr):
        m = _TOKEN.match(expr, pos)
        if not m:
            raise KExprError(f"cannot parse -k expression {expr!r} at {pos}")
        out.append(m.group(1))
        pos = m.end()
    return out


def matches(expr: str, name: str) -> bool:
    """Evaluate ``expr`` against ``name`` (recursive descent: or < and < not < atom)."""
    toks = _tokens(expr)
    name = name.lower()
    i = 0

    def peek() -> str | None:
        return toks[i] if i < len(toks) else None

    def take() -> str:
        nonlocal i
        if i >= len(toks):
            raise KExprError(f"unexpected end of -k expression {expr!r}")
        i += 1
        return toks[i - 1]

    def p_or() -> bool:
        v = p_and()
        while peek() == "or":
            take()
            v = p_and() or v
        return v

    def p_and() -> bool:
        v = p_not()
        while peek() == "and":
            take()
            v = p_not() and v
        return v

    def p_not() -> bool:
        if peek() == "not":
            take()
            return not p_not()
        return atom()

    def atom() -> bool:
        t = take()
        if t == "(":
            v = p_or()
            if take() != ")":
                raise KExprError(f"unbalanced parentheses in {expr!r}")
            return v
        if t in ("and", "or", ")"):
            raise KExprError(f"unexpected {t!r} in -k expression {expr!r}")
        return t.lower() in name

    if not toks:
        return True
    v = p_or()
    if i != len(toks):
        raise KExprError(f"trailing tokens in -k expression {expr!r}")
    return v
