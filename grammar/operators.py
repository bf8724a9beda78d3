"""The four operators of the grammar space (paper Section IV-B) and their domains.

Every function here is deterministic: it applies one operator with all of its choices given and
returns a new :class:`~grammar.structure.Structure` (never mutating). The random choices and
their exact probabilities live in :mod:`grammar.proposal`. A result may be invalid (see
:func:`grammar.structure.structure_problem`); the proposal then treats the move as rejected.

- ``merge(A_j, A_k)``: a new nonterminal with the union of their productions replaces both
  everywhere; productions that become identical collapse into one.
- ``split(A_i)``: the inverse of merge. Every production that involves ``A_i`` (as left-hand side
  or on the right) has *variants*: a choice of ``A_j``/``A_k`` for its left-hand side (if it is
  ``A_i``) and for each occurrence of ``A_i``. A split keeps a non-empty set of variants of each
  such production. With one variant each this is the paper's split; keeping two variants undoes
  a merge under which two productions collapsed (see :mod:`grammar.proposal`).
- ``chunk(r)``: a new nonterminal ``N -> r`` replaces every occurrence of the sequence ``r``
  (left to right, non-overlapping) in every other production.
- ``insert(A)``: every occurrence of ``A`` (which has exactly one production) is replaced by that
  production and ``A`` is removed.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping, Sequence

from grammar.structure import Rhs, Structure

CanFollow = Callable[[str, str], bool] | Collection[tuple[str, str]]
"""The continuity relation of merge: "terminal b may follow terminal a"."""


def merge(structure: Structure, first: str, second: str, name: str | None = None) -> Structure:
    """Merge two nonterminals into ``name`` (a fresh name by default)."""
    name = name or structure.fresh_name()
    mapping = {first: name, second: name}
    rules: dict[str, dict[Rhs, None]] = {}
    for lhs, rhss in structure.rules.items():
        bucket = rules.setdefault(mapping.get(lhs, lhs), {})
        for rhs in rhss:
            bucket[tuple(mapping.get(s, s) for s in rhs)] = None
    return Structure(structure.start, {lhs: tuple(b) for lhs, b in rules.items()})


def involved_productions(structure: Structure, target: str) -> list[tuple[str, Rhs]]:
    """The productions a split of ``target`` rewrites: its own and those that mention it."""
    return [(lhs, rhs) for lhs, rhs in structure.pairs() if lhs == target or target in rhs]


def variant_count(lhs: str, rhs: Rhs, target: str) -> int:
    """How many variants a production has in a split of ``target``."""
    return (2 if lhs == target else 1) << rhs.count(target)


def apply_variant(
    lhs: str, rhs: Rhs, target: str, variant: int, names: tuple[str, str]
) -> tuple[str, Rhs]:
    """Variant ``variant`` of a production: bit 0 picks the left-hand side (own productions),
    the following bits pick ``names[0]``/``names[1]`` for each occurrence, left to right."""
    if lhs == target:
        lhs = names[variant & 1]
        variant >>= 1
    out = []
    for symbol in rhs:
        if symbol == target:
            out.append(names[variant & 1])
            variant >>= 1
        else:
            out.append(symbol)
    return lhs, tuple(out)


def split(
    structure: Structure,
    target: str,
    variants: Sequence[Iterable[int]],
    names: tuple[str, str] | None = None,
) -> Structure:
    """Split ``target`` keeping the given variants.

    Args:
        structure: the structure.
        target: the nonterminal to split.
        variants: for each production of :func:`involved_productions` (same order), the variant
            indices to keep (see :func:`apply_variant`).
        names: the two new names; fresh ones by default.
    """
    if names is None:
        first = structure.fresh_name()
        names = (first, structure.fresh_name([first]))
    involved = involved_productions(structure, target)
    chosen = {
        pair: [apply_variant(*pair, target, v, names) for v in vs]
        for pair, vs in zip(involved, variants, strict=True)
    }
    pairs: list[tuple[str, Rhs]] = []
    for pair in structure.pairs():
        pairs.extend(chosen.get(pair, [pair]))
    order = [structure.start]
    for lhs in structure.rules:
        order.extend(names if lhs == target else [lhs])
    rules: dict[str, dict[Rhs, None]] = {lhs: {} for lhs in dict.fromkeys(order)}
    for lhs, rhs in pairs:
        rules[lhs][rhs] = None
    return Structure(structure.start, {lhs: tuple(b) for lhs, b in rules.items()})


def replace_sequence(rhs: Rhs, sequence: Rhs, name: str) -> Rhs:
    """``rhs`` with every occurrence of ``sequence`` replaced by ``name`` (left to right)."""
    size = len(sequence)
    out: list[str] = []
    index = 0
    while index < len(rhs):
        if rhs[index : index + size] == sequence:
            out.append(name)
            index += size
        else:
            out.append(rhs[index])
            index += 1
    return tuple(out)


def chunk(structure: Structure, sequence: Rhs, name: str | None = None) -> Structure:
    """Introduce ``name -> sequence`` and replace the sequence everywhere else."""
    name = name or structure.fresh_name()
    rules: dict[str, dict[Rhs, None]] = {}
    for lhs, rhss in structure.rules.items():
        bucket = rules.setdefault(lhs, {})
        for rhs in rhss:
            bucket[replace_sequence(rhs, sequence, name)] = None
    rules[name] = {tuple(sequence): None}
    return Structure(structure.start, {lhs: tuple(b) for lhs, b in rules.items()})


def insert(structure: Structure, target: str) -> Structure:
    """Replace every occurrence of ``target`` by its single production and drop its rule."""
    (body,) = structure.rules[target]
    rules: dict[str, dict[Rhs, None]] = {}
    for lhs, rhss in structure.rules.items():
        if lhs == target:
            continue
        bucket = rules.setdefault(lhs, {})
        for rhs in rhss:
            out: list[str] = []
            for symbol in rhs:
                if symbol == target:
                    out.extend(body)
                else:
                    out.append(symbol)
            bucket[tuple(out)] = None
    return Structure(structure.start, {lhs: tuple(b) for lhs, b in rules.items()})


# -- domains -----------------------------------------------------------------------------------


def split_domain(structure: Structure) -> list[str]:
    """Nonterminals other than START with at least two productions.

    The paper also asks for at least two occurrences; this split can keep two variants of one
    occurrence (see :mod:`grammar.proposal`), so one occurrence suffices, and without it the
    merge of two nonterminals used once (``START -> D1 | D2``) could never be undone.
    """
    return [
        lhs for lhs, rhss in structure.rules.items() if lhs != structure.start and len(rhss) >= 2
    ]


def insert_domain(structure: Structure, min_occurrences: int = 1) -> list[str]:
    """Nonterminals other than START with exactly one production (and at least
    ``min_occurrences`` occurrences; 1, the paper's domain, puts no restriction)."""
    return [
        lhs
        for lhs, rhss in structure.rules.items()
        if lhs != structure.start
        and len(rhss) == 1
        and (min_occurrences <= 1 or structure.occurrences(lhs) >= min_occurrences)
    ]


def chunk_domain(structure: Structure, min_occurrences: int = 1) -> dict[Rhs, None]:
    """The distinct contiguous subsequences of length >= 2 of all productions, in order of first
    appearance, except the whole production of a nonterminal that has only that production
    (chunking it would only add a unit chain ``A -> N -> r``, and repeating that makes the state
    space unbounded: ``A -> N -> N2 -> ... -> r``). The whole production of a nonterminal with
    several productions stays in the domain: ``START -> pick_far TO | N3`` chunked at
    ``pick_far TO`` is the reverse of inserting ``N1 -> pick_far TO``. With ``min_occurrences``
    > 1 only sequences with that many (non-overlapping, left-to-right) occurrences count: the
    matching insert domain keeps the two operators each other's reverse.
    """
    whole = {rhss[0] for rhss in structure.rules.values() if len(rhss) == 1}
    counts: dict[Rhs, int] = {}
    for rhss in structure.rules.values():
        for rhs in rhss:
            for begin in range(len(rhs) - 1):
                for end in range(begin + 2, len(rhs) + 1):
                    piece = rhs[begin:end]
                    counts[piece] = counts.get(piece, 0) + 1
    if min_occurrences <= 1:
        return {piece: None for piece in counts if piece not in whole}
    # Raw counts equal the non-overlapping ones unless occurrences can overlap.
    return {
        piece: None
        for piece, count in counts.items()
        if count >= min_occurrences
        and piece not in whole
        and (not _has_border(piece) or sequence_occurrences(structure, piece) >= min_occurrences)
    }


def _has_border(piece: Rhs) -> bool:
    """Whether a proper prefix equals a suffix: only then can two occurrences overlap."""
    return any(piece[:size] == piece[-size:] for size in range(1, len(piece)))


def sequence_occurrences(structure: Structure, sequence: Rhs) -> int:
    """Non-overlapping occurrences of ``sequence`` (as :func:`chunk` replaces them)."""
    total = 0
    for rhss in structure.rules.values():
        for rhs in rhss:
            total += (len(rhs) - len(replace_sequence(rhs, sequence, ""))) // (len(sequence) - 1)
    return total


def merge_domain(
    structure: Structure, can_follow: CanFollow | None = None
) -> list[tuple[str, str]]:
    """Unordered pairs of distinct nonterminals other than START that may be merged.

    Without ``can_follow`` every pair is allowed. With it, a pair ``(A_j, A_k)`` is allowed iff
    after the merge every boundary of the merged nonterminal stays continuous: every terminal that
    can end a string just before an occurrence of ``A_j`` or ``A_k`` (their *precede* sets) may be
    followed by every terminal that can begin a string of either (their *first* sets), and every
    terminal that can end a string of either (*last* sets) may be followed by every terminal that
    can come right after an occurrence of either (*follow* sets). The sets are the usual LL-style
    closures over the whole grammar; the start and end of a sentence impose nothing.
    """
    names = [lhs for lhs in structure.rules if lhs != structure.start]
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
    if can_follow is None:
        return pairs
    follows = follow_predicate(can_follow)
    first, last, precede, follow = boundary_sets(structure)

    def allowed(a: str, b: str) -> bool:
        begins = first[a] | first[b]
        ends = last[a] | last[b]
        return all(follows(p, f) for p in precede[a] | precede[b] for f in begins) and all(
            follows(e, q) for e in ends for q in follow[a] | follow[b]
        )

    return [(a, b) for a, b in pairs if allowed(a, b)]


def follow_predicate(can_follow: CanFollow) -> Callable[[str, str], bool]:
    """``can_follow`` as a predicate (a set of pairs becomes a membership test)."""
    if callable(can_follow):
        return can_follow
    allowed = frozenset(can_follow)
    return lambda a, b: (a, b) in allowed


def boundary_sets(
    structure: Structure,
) -> tuple[dict[str, set[str]], dict[str, set[str]], dict[str, set[str]], dict[str, set[str]]]:
    """``(first, last, precede, follow)`` terminal sets of every nonterminal."""
    rules = structure.rules
    first: dict[str, set[str]] = {lhs: set() for lhs in rules}
    last: dict[str, set[str]] = {lhs: set() for lhs in rules}

    def edge(symbol: str, table: Mapping[str, set[str]]) -> set[str]:
        return table[symbol] if symbol in rules else {symbol}

    changed = True
    while changed:
        changed = False
        for lhs, rhss in rules.items():
            for rhs in rhss:
                for table, symbol in ((first, rhs[0]), (last, rhs[-1])):
                    new = edge(symbol, table) - table[lhs]
                    if new:
                        table[lhs] |= new
                        changed = True
    precede: dict[str, set[str]] = {lhs: set() for lhs in rules}
    follow: dict[str, set[str]] = {lhs: set() for lhs in rules}
    changed = True
    while changed:
        changed = False
        for lhs, rhss in rules.items():
            for rhs in rhss:
                for index, symbol in enumerate(rhs):
                    if symbol not in rules:
                        continue
                    before = edge(rhs[index - 1], last) if index > 0 else precede[lhs]
                    after = edge(rhs[index + 1], first) if index + 1 < len(rhs) else follow[lhs]
                    for table, new in ((precede, before), (follow, after)):
                        if not new <= table[symbol]:
                            table[symbol] |= new
                            changed = True
    return first, last, precede, follow
