"""An independent LTL semantics on lasso words u · v^ω (no automata): the positions of the lasso
that satisfy each subformula, by fixpoints over the successor function (test oracle only)."""

from __future__ import annotations

import spot


def holds(f: spot.formula, prefix: list[set[str]], cycle: list[set[str]]) -> bool:
    """Whether the lasso prefix · cycle^ω satisfies ``f`` at position 0."""
    word = list(prefix) + list(cycle)
    n = len(word)

    def succ(i):
        return i + 1 if i + 1 < n else len(prefix)

    def sat(g) -> set[int]:
        k = g.kind()
        if k == spot.op_tt:
            return set(range(n))
        if k == spot.op_ff:
            return set()
        if k == spot.op_ap:
            return {i for i in range(n) if g.ap_name() in word[i]}
        if k == spot.op_Not:
            return set(range(n)) - sat(g[0])
        if k == spot.op_And:
            out = set(range(n))
            for c in g:
                out &= sat(c)
            return out
        if k == spot.op_Or:
            out = set()
            for c in g:
                out |= sat(c)
            return out
        if k == spot.op_Implies:
            return (set(range(n)) - sat(g[0])) | sat(g[1])
        if k == spot.op_Equiv:
            a, b = sat(g[0]), sat(g[1])
            return {i for i in range(n) if (i in a) == (i in b)}
        if k == spot.op_X:
            a = sat(g[0])
            return {i for i in range(n) if succ(i) in a}
        if k == spot.op_F:
            return until(set(range(n)), sat(g[0]))
        if k == spot.op_G:
            return set(range(n)) - until(set(range(n)), set(range(n)) - sat(g[0]))
        if k == spot.op_U:
            return until(sat(g[0]), sat(g[1]))
        if k == spot.op_R:  # a R b = !(!a U !b)
            a, b = sat(g[0]), sat(g[1])
            return set(range(n)) - until(set(range(n)) - a, set(range(n)) - b)
        if k == spot.op_W:  # a W b = (a U b) | G a
            a, b = sat(g[0]), sat(g[1])
            ga = set(range(n)) - until(set(range(n)), set(range(n)) - a)
            return until(a, b) | ga
        raise ValueError(f"ltl_oracle: operator {g.kindstr()} is outside the oracle's semantics")

    def until(a: set[int], b: set[int]) -> set[int]:
        out = set(b)
        changed = True
        while changed:
            changed = False
            for i in range(n):
                if i not in out and i in a and succ(i) in out:
                    out.add(i)
                    changed = True
        return out

    return 0 in sat(f)
