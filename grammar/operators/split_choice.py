"""The split's random choices, as counts: which variant choices are usable, and how likely.

A split of ``A_i`` rewrites every production that involves it (see
:func:`grammar.operators.split.involved_productions`); a production is described here by
``(own, occurrences)``: whether ``A_i`` is its left-hand side, and how often ``A_i`` occurs in it.
The draw of the variants is conditioned on both new nonterminals getting a production and an
occurrence (:func:`split_is_usable`); :func:`split_condition_probability` is the probability of
that condition, by which the split's proposal probability divides.
"""

from __future__ import annotations


def split_condition_probability(counts: list[tuple[bool, int]], duplicate: float) -> float:
    """P(both new nonterminals have a production and an occurrence), by inclusion-exclusion
    over the events "no occurrence of A_j / of A_k", "no production of A_j / of A_k"."""
    total = 0.0
    for events in range(16):
        no_j, no_k, no_rule_j, no_rule_k = (bool(events >> bit & 1) for bit in range(4))
        product = 1.0
        for own, occurrences in counts:
            if occurrences == 0:
                labels = 1
            elif no_j and no_k:
                labels = 0
            elif no_j or no_k:
                labels = 1
            else:
                labels = 1 << occurrences
            sides = (2 - no_rule_j - no_rule_k) if own else 1
            allowed = labels * sides
            size = (2 if own else 1) << occurrences
            product *= (1.0 - duplicate) * allowed / size + duplicate * (
                allowed * (allowed - 1) / (size * (size - 1))
            )
        total += (-1) ** bin(events).count("1") * product
    return max(total, 0.0)


def split_is_usable(counts: list[tuple[bool, int]], variants: list[tuple[int, ...]]) -> bool:
    """Whether both new names get a production and an occurrence (name 0 / name 1 bits)."""
    rules = [False, False]
    used = [False, False]
    for (own, occurrences), chosen in zip(counts, variants, strict=True):
        for variant in chosen:
            if own:
                rules[variant & 1] = True
                variant >>= 1
            for _ in range(occurrences):
                used[variant & 1] = True
                variant >>= 1
    return all(rules) and all(used)
