"""The kitchen's symbolic logic: primitive names, feasibility, outcomes, the valid language."""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest
from scipy.stats import chisquare

from envs.kitchen.logic import (
    HOME,
    KITCHEN_PRIMITIVES,
    MUST_PRECEDE,
    PRIMITIVE_SUBTASK,
    SUBTASKS,
    KitchenHand,
    blocked_subtasks,
    check_tasks,
    feasible_mask,
    is_valid_sequence,
    kitchen_outcome,
    random_order,
    sequence_order,
    subtask_primitives,
    task_sequence,
    valid_orders,
    valid_sequences,
)


def test_primitive_names_show_the_structure() -> None:
    assert len(KITCHEN_PRIMITIVES) == len(set(KITCHEN_PRIMITIVES)) == 3 * 7 + 2
    assert subtask_primitives("microwave") == (
        "reach_microwave",
        "close",
        "pull_microwave",
        "open",
        "retreat_microwave",
    )
    for subtask in SUBTASKS:
        names = subtask_primitives(subtask)
        assert set(names) <= set(KITCHEN_PRIMITIVES)
        assert names[1:4:2] == ("close", "open")  # shared hand primitives
        assert all(" " not in name for name in names)
    with pytest.raises(ValueError, match="unknown kitchen subtask"):
        subtask_primitives("oven")


# --- an independent oracle of the language: search over the env's symbolic effects --------


def _effect(state: tuple, name: str) -> tuple:
    """The symbolic effect of a successful primitive on (place, closed, completed)."""
    place, closed, completed = state
    if name == "close":
        return place, True, completed
    if name == "open":
        return place, False, completed
    subtask = PRIMITIVE_SUBTASK[name]
    if name.startswith("reach_"):
        return subtask, closed, completed
    if name.startswith("retreat_"):
        return HOME, closed, completed
    return place, closed, completed | {subtask}


def _fewest_to_finish(state: tuple, tasks: tuple[str, ...]) -> int:
    """A lower bound on the primitives still needed (prunes the search, never a solution)."""
    place, closed, completed = state
    left = len([t for t in tasks if t not in completed])
    if place == HOME:
        return 5 * left + closed
    if place in tasks and place not in completed:
        return 5 * left - 1 - closed  # finish this block: (close) motion open retreat
    return 5 * left + 1 + closed  # (open) retreat first


def _language_by_search(tasks: tuple[str, ...]) -> set[tuple[str, ...]]:
    """Every sequence of 5 primitives per subtask that the feasibility mask allows step by step
    and that ends with all ``tasks`` completed, the hand home and open."""
    found = set()
    length = 5 * len(tasks)
    frontier = [((), (HOME, False, frozenset()))]
    for step in range(length):
        grown = []
        for sequence, state in frontier:
            if step + _fewest_to_finish(state, tasks) > length:
                continue
            place, closed, completed = state
            remaining = [t for t in tasks if t not in completed]
            mask = feasible_mask(
                KITCHEN_PRIMITIVES,
                KitchenHand(place, closed),
                remaining,
                blocked_subtasks(completed),
            )
            for name in np.asarray(KITCHEN_PRIMITIVES)[mask]:
                grown.append((sequence + (str(name),), _effect(state, str(name))))
        frontier = grown
    for sequence, (place, closed, completed) in frontier:
        outcome = kitchen_outcome(tasks, (), completed, place == HOME and not closed)
        if outcome.success:
            found.add(sequence)
    return found


@pytest.mark.parametrize(
    "tasks",
    [
        ("microwave",),
        ("kettle", "light switch"),
        ("slide cabinet", "hinge cabinet"),
        ("slide cabinet", "hinge cabinet", "top burner"),
        ("microwave", "kettle", "hinge cabinet", "top burner"),
    ],
)
def test_valid_sequences_are_what_the_masks_and_outcomes_allow(tasks: tuple[str, ...]) -> None:
    assert set(valid_sequences(tasks=tasks)) == _language_by_search(tasks)


def test_language_sizes_by_counting_orders() -> None:
    # Independent count: all orders of all k-subsets, minus those with the hinge cabinet
    # before the slide cabinet or the top burner.
    def count(k: int) -> int:
        total = 0
        for subset in itertools.combinations(SUBTASKS, k):
            for order in itertools.permutations(subset):
                if "hinge cabinet" in order:
                    hinge = order.index("hinge cabinet")
                    if any(t in order[hinge:] for t in ("slide cabinet", "top burner")):
                        continue
                total += 1
        return total

    for k in (1, 2, 4, 7):
        assert len(valid_sequences(k)) == count(k)
    assert len(valid_sequences(4)) == 632
    sequences = valid_sequences(4)
    assert len(set(sequences)) == len(sequences) and list(sequences) == sorted(sequences)
    assert all(len(s) == 20 for s in sequences)


def test_membership_test_agrees_with_the_list() -> None:
    rng = np.random.default_rng(0)
    language = set(valid_sequences(3))
    candidates = list(language)
    for sequence in list(language)[:200]:  # mutations: swaps, drops, block swaps, foreign tail
        swapped = list(sequence)
        i, j = rng.choice(len(sequence), 2, replace=False)
        swapped[i], swapped[j] = swapped[j], swapped[i]
        blocks = [sequence[k : k + 5] for k in range(0, 15, 5)]
        candidates += [
            tuple(swapped),
            sequence[:-1],
            sequence[5:],
            tuple(blocks[1] + blocks[0] + blocks[2]),
            sequence + subtask_primitives("kettle"),
            sequence[:5] + sequence[:5] + sequence[10:],
        ]
    for candidate in candidates:
        assert is_valid_sequence(candidate, 3) == (candidate in language), candidate
    assert not is_valid_sequence((), 3)


def test_membership_with_a_fixed_set() -> None:
    tasks = ("slide cabinet", "hinge cabinet")
    good = task_sequence(("slide cabinet", "hinge cabinet"))
    assert is_valid_sequence(good, tasks=tasks)
    assert not is_valid_sequence(task_sequence(("hinge cabinet", "slide cabinet")), tasks=tasks)
    assert not is_valid_sequence(good, tasks=("slide cabinet", "kettle"))
    assert sequence_order(good) == tasks
    assert valid_orders(tasks) == (tasks,)


def test_orders_respect_the_hinge_door() -> None:
    assert ("slide cabinet", "hinge cabinet") in MUST_PRECEDE
    assert blocked_subtasks(("hinge cabinet",)) == {"slide cabinet", "top burner"}
    assert blocked_subtasks(("microwave", "slide cabinet")) == frozenset()


def test_check_tasks() -> None:
    assert check_tasks(["kettle", "microwave"]) == ("microwave", "kettle")
    for bad, message in [(["oven"], "unknown"), (["kettle", "kettle"], "repeated"), ([], "least")]:
        with pytest.raises(ValueError, match=message):
            check_tasks(bad)


def test_random_orders_are_uniform() -> None:
    # Seed 0; the chi-square test fails with probability 0.001 for a uniform sampler.
    rng = np.random.default_rng(0)
    sets = Counter(frozenset(random_order(rng, 4)) for _ in range(3500))
    assert len(sets) == 35
    assert chisquare(list(sets.values())).pvalue > 1e-3
    tasks = ("slide cabinet", "top burner", "hinge cabinet", "kettle")
    orders = Counter(random_order(rng, tasks=tasks) for _ in range(1600))
    assert set(orders) == set(valid_orders(tasks)) and len(orders) == 8
    assert chisquare(list(orders.values())).pvalue > 1e-3


def _mask(place: str, closed: bool, remaining: tuple[str, ...], blocked=()) -> set[str]:
    mask = feasible_mask(KITCHEN_PRIMITIVES, KitchenHand(place, closed), remaining, blocked)
    return {name for name, ok in zip(KITCHEN_PRIMITIVES, mask, strict=True) if ok}


def test_feasibility_rules() -> None:
    assert _mask(HOME, False, ("microwave", "kettle")) == {"reach_microwave", "reach_kettle"}
    assert _mask(HOME, False, ("slide cabinet",), blocked=("slide cabinet",)) == set()
    assert _mask(HOME, True, ("microwave",)) == {"open"}
    assert _mask("microwave", False, ("microwave",)) == {"close", "retreat_microwave"}
    assert _mask("microwave", True, ("microwave",)) == {"pull_microwave", "open"}
    # Done (or never asked): the subtask's motion is not feasible, its retreat still is.
    assert _mask("microwave", True, ()) == {"open"}
    assert _mask("microwave", False, ()) == {"close", "retreat_microwave"}
    with pytest.raises(ValueError, match="no feasibility rule"):
        feasible_mask(("dance",), KitchenHand(HOME, False), ())


def test_outcome_counts_asked_completions_and_needs_the_hand_home() -> None:
    tasks = ("microwave", "kettle")
    step = kitchen_outcome(tasks, (), ("microwave", "light switch"), False)
    assert step.reward == 1.0 and not step.terminated
    assert kitchen_outcome(tasks, ("microwave",), ("microwave", "kettle"), False).reward == 1.0
    done = kitchen_outcome(tasks, ("microwave", "kettle"), ("microwave", "kettle"), True)
    assert done.success and done.terminated and done.reward == 0.0
    assert not kitchen_outcome(tasks, (), ("microwave",), True).terminated
    blocked = kitchen_outcome(("slide cabinet", "hinge cabinet"), (), ("hinge cabinet",), True)
    assert blocked.terminated and not blocked.success and blocked.reason == "blocked"
    assert not kitchen_outcome(
        ("slide cabinet", "hinge cabinet"), (), ("hinge cabinet",), False
    ).terminated


def test_the_demonstrated_orders_cut_per_subtask() -> None:
    from envs.kitchen.logic import (
        DEMONSTRATED_ORDERS,
        SUBTASKS,
        is_valid_order,
        subtask_blocks,
        subtask_primitives,
    )

    assert len(DEMONSTRATED_ORDERS) == 3 and all(map(is_valid_order, DEMONSTRATED_ORDERS))
    blocks = subtask_blocks(DEMONSTRATED_ORDERS)
    assert len(blocks) == 12
    assert {block[0] for block in blocks} == {subtask_primitives(s)[0] for s in SUBTASKS}
    flat = tuple(p for block in blocks for p in block)
    assert flat == tuple(p for order in DEMONSTRATED_ORDERS for p in task_sequence(order))
