"""The v1 language against an independent enumeration: a search over the primitives' symbolic
effects in every kind of situation v1 resets to."""

from __future__ import annotations

import itertools

import pytest

from envs.logic import HandState, feasible_mask
from envs.tictactoe.logic import (
    CELLS,
    PRIMITIVES_V1,
    SOURCES,
    StoneState,
    tictactoe_v1_outcome,
    valid_turns_v1,
)

# A symbolic state: (arm, closed, held, stones) with arm "home", a source, a cell or "away";
# held a source name or None; stones: source -> where its stone is ("source", a cell, "dropped").
State = tuple[str, bool, str | None, tuple[tuple[str, str], ...]]


def _step(state: State, name: str, taken: frozenset[str]) -> State | None:
    """The effect of ``name``, or None if the mask forbids it (no pick from an empty source, no
    place on a taken cell or without a stone, ...)."""
    arm, closed, held, stones = state
    where = dict(stones)
    occupied = taken | {w for w in where.values() if w in CELLS}
    if name.startswith("pick_"):
        source = name.removeprefix("pick_")
        if closed or held is not None or where.get(source) != "source":
            return None
        return source, closed, held, stones
    if name.startswith("place_"):
        cell = name.removeprefix("place_")
        if held is None or cell in occupied:
            return None
        return cell, closed, held, stones
    if name == "close":
        if closed or held is not None:
            return None
        grasped = arm if arm in where and where[arm] == "source" else None
        return arm, True, grasped, stones
    if name == "open":
        if not closed:
            return None
        if held is not None:
            where[held] = arm if arm in CELLS else ("source" if arm == held else "dropped")
        return arm, False, None, tuple(sorted(where.items()))
    assert name == "home"
    return "home", closed, held, stones


def _success(state: State, taken: frozenset[str]) -> bool:
    arm, closed, held, stones = state
    placed = any(w in CELLS and w not in taken for _, w in stones)
    return arm == "home" and not closed and held is None and placed


def _succeeding(stocked: tuple[str, ...], taken: frozenset[str], length: int) -> set[tuple]:
    """Every sequence of at most ``length`` primitives that ends in success (and not before)."""
    start: State = ("home", False, None, tuple(sorted((s, "source") for s in stocked)))
    found, frontier = set(), [((), start)]
    for _ in range(length):
        next_frontier = []
        for sequence, state in frontier:
            for name in PRIMITIVES_V1:
                after = _step(state, name, taken)
                if after is None:
                    continue
                if _success(after, taken):
                    found.add((*sequence, name))
                elif not any(w == "dropped" for _, w in after[3]):
                    next_frontier.append(((*sequence, name), after))
        frontier = next_frontier
    return found


def _wastes(sequence: tuple, succeeding: set[tuple]) -> bool:
    """Some proper subsequence of ``sequence`` also succeeds."""
    return any(
        sub in succeeding
        for k in range(1, len(sequence))
        for sub in itertools.combinations(sequence, k)
    )


def _situations() -> list[tuple[tuple[str, ...], frozenset[str]]]:
    """Every stocked subset with the taken sets of 0, 1 and 6 cells (all of them)."""
    stocked = [("near",), ("far",), ("near", "far")]
    takens = [frozenset(c) for k in (0, 1, 6) for c in itertools.combinations(CELLS, k)]
    return [(s, t) for s in stocked for t in takens]


@pytest.mark.slow
def test_language_is_the_minimal_succeeding_sequences_of_a_search() -> None:
    language: set[tuple] = set()
    for stocked, taken in _situations():
        succeeding = _succeeding(stocked, taken, 6)
        minimal = {s for s in succeeding if not _wastes(s, succeeding)}
        language |= minimal
    assert language == set(valid_turns_v1())


def test_language_matches_the_search_in_sample_situations() -> None:
    language: set[tuple] = set()
    for stocked, taken in [(("near", "far"), frozenset()), (("far",), frozenset(CELLS[:6]))]:
        succeeding = _succeeding(stocked, taken, 5)
        language |= {s for s in succeeding if not _wastes(s, succeeding)}
    # The first situation admits every turn; the second only far picks into cells 6-8.
    assert language == set(valid_turns_v1())
    assert len(valid_turns_v1()) == len(SOURCES) * len(CELLS) == 18


def test_every_reset_situation_admits_a_turn_and_each_turn_some_situation() -> None:
    for stocked, taken in _situations():
        valid = [t for t in valid_turns_v1() if t[0][5:] in stocked and t[2][6:] not in taken]
        assert valid
        assert set(valid) <= _succeeding(stocked, taken, 5)


def test_mask_forbids_taken_cells_and_empty_sources() -> None:
    names = PRIMITIVES_V1
    holding = HandState(gripper_closed=True, holding=True)
    mask = feasible_mask(names, holding, targets={"place_cell4": False})
    assert not mask[names.index("place_cell4")] and mask[names.index("place_cell0")]
    empty_open = HandState(gripper_closed=False, holding=False)
    mask = feasible_mask(names, empty_open, supply={"pick_near": False, "pick_far": True})
    assert not mask[names.index("pick_near")] and mask[names.index("pick_far")]


def test_outcome_rules() -> None:
    placed = StoneState(cell="cell4", at_supply=False)
    waiting = StoneState(cell=None, at_supply=True)
    board = StoneState(cell="cell0", at_supply=True)
    free = tuple(c for c in CELLS if c != "cell0")
    win = tictactoe_v1_outcome([placed, waiting], [board], free, True, True)
    assert win.success and win.terminated and win.reward == 1.0
    assert not tictactoe_v1_outcome([placed], [board], free, True, False).terminated
    assert not tictactoe_v1_outcome([placed], [board], free, False, True).success
    in_taken = tictactoe_v1_outcome([placed], [], ("cell0",), True, True)
    assert not in_taken.success and not in_taken.terminated
    pushed = StoneState(cell="cell1", at_supply=False)
    assert tictactoe_v1_outcome([placed], [pushed], free, True, True).reason == "stone_disturbed"
    lost = StoneState(cell=None, at_supply=False)
    assert tictactoe_v1_outcome([lost], [], free, True, True).reason == "stone_outside_board"
    fallen = StoneState(cell=None, on_table=False)
    assert tictactoe_v1_outcome([waiting], [fallen], free, True, True).reason == "stone_off_table"
