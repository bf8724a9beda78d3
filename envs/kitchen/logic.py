"""Symbolic logic of the kitchen task: subtasks, primitive names, feasibility, valid sequences.

Pure Python/numpy, no MuJoCo. The env (``envs/kitchen/env.py``) reduces the physical state after
each primitive to the facts below (where the hand is, whether the gripper is closed, which
subtasks the kitchen counts as completed) and asks these functions what they mean.

Each subtask is one block of five primitives (:func:`subtask_primitives`)::

    reach_<s>  close  <verb>_<s>  open  retreat_<s>

``reach_<s>`` moves from home to the subtask's handle, ``close`` and ``open`` are the shared
hand primitives (the same gripper motion wherever it happens), ``<verb>_<s>`` is the motion that
does the subtask (pull the microwave door, carry the kettle, ...) and ``retreat_<s>`` backs off
and returns home. A task asks for a set of subtasks, to be done in any order but one physical
constraint: the open hinge door stands in front of the slide door's handle and above the top
burner's knob, so those two must be done before the hinge cabinet (:data:`MUST_PRECEDE`;
measured with the scripted demonstrator: of the 42 ordered pairs of subtasks, exactly these two
fail when the hinge cabinet comes first).
"""

from __future__ import annotations

import itertools
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from envs.logic import Outcome

SUBTASKS: tuple[str, ...] = (
    "microwave",
    "kettle",
    "light switch",
    "slide cabinet",
    "hinge cabinet",
    "top burner",
    "bottom burner",
)
"""The seven subtasks, named as gymnasium-robotics' ``FrankaKitchen-v1`` names them."""

SHORT_NAMES: dict[str, str] = {
    "microwave": "microwave",
    "kettle": "kettle",
    "light switch": "light",
    "slide cabinet": "slide",
    "hinge cabinet": "hinge",
    "top burner": "top_knob",
    "bottom burner": "bottom_knob",
}
"""The subtask's name inside primitive names (no spaces: primitives are grammar terminals)."""

VERBS: dict[str, str] = {
    "microwave": "pull_microwave",
    "kettle": "carry_kettle",
    "light switch": "push_light",
    "slide cabinet": "push_slide",
    "hinge cabinet": "pull_hinge",
    "top burner": "turn_top_knob",
    "bottom burner": "turn_bottom_knob",
}
"""The primitive that does each subtask once the hand is at its handle."""

HAND_PRIMITIVES: tuple[str, ...] = ("close", "open")
"""The shared hand primitives (gripper closes / opens, arm held)."""

#: ``(a, b)``: ``a`` must be done before ``b`` when a task asks for both (see the docstring).
MUST_PRECEDE: frozenset[tuple[str, str]] = frozenset(
    {("slide cabinet", "hinge cabinet"), ("top burner", "hinge cabinet")}
)

HOME = "home"
"""The hand's place when it is at its home position (see :class:`KitchenHand`)."""

#: The env's default truncation: six primitives per asked subtask (five do it).
PRIMITIVES_PER_SUBTASK_BUDGET = 6

#: Three demonstrated orders that together show every subtask: the demonstrations of the
#: kitchen's pipeline benchmark and of ``compare`` (cut per subtask, :func:`subtask_blocks`).
DEMONSTRATED_ORDERS: tuple[tuple[str, ...], ...] = (
    ("microwave", "kettle", "light switch", "slide cabinet"),
    ("top burner", "bottom burner", "hinge cabinet", "microwave"),
    ("slide cabinet", "light switch", "kettle", "bottom burner"),
)


def subtask_primitives(subtask: str) -> tuple[str, str, str, str, str]:
    """The five primitives of one subtask: reach, close, the subtask's motion, open, retreat.

    Raises:
        ValueError: not one of :data:`SUBTASKS`.
    """
    if subtask not in SHORT_NAMES:
        raise ValueError(f"unknown kitchen subtask {subtask!r} (one of {', '.join(SUBTASKS)})")
    short = SHORT_NAMES[subtask]
    return (f"reach_{short}", "close", VERBS[subtask], "open", f"retreat_{short}")


KITCHEN_PRIMITIVES: tuple[str, ...] = (
    tuple(
        name
        for subtask in SUBTASKS
        for name in (
            f"reach_{SHORT_NAMES[subtask]}",
            VERBS[subtask],
            f"retreat_{SHORT_NAMES[subtask]}",
        )
    )
    + HAND_PRIMITIVES
)
"""The action order of the kitchen env: per subtask reach, motion, retreat; then close, open."""

#: The subtask each arm primitive belongs to.
PRIMITIVE_SUBTASK: dict[str, str] = {
    name: subtask
    for subtask in SUBTASKS
    for name in subtask_primitives(subtask)
    if name not in HAND_PRIMITIVES
}


def check_tasks(tasks: Iterable[str]) -> tuple[str, ...]:
    """The subtasks in :data:`SUBTASKS` order, checked.

    Raises:
        ValueError: an unknown or repeated subtask, or no subtask at all.
    """
    tasks = list(tasks)
    unknown = [t for t in tasks if t not in SUBTASKS]
    if unknown:
        raise ValueError(f"unknown kitchen subtasks {unknown} (choose from {', '.join(SUBTASKS)})")
    if len(set(tasks)) != len(tasks):
        raise ValueError(f"kitchen subtasks repeated in {tasks}")
    if not tasks:
        raise ValueError("a kitchen task needs at least one subtask")
    return tuple(t for t in SUBTASKS if t in tasks)


def task_arguments(
    tasks: Iterable[str] | None, n_tasks: int, owner: str
) -> tuple[tuple[str, ...] | None, int]:
    """The ``tasks`` / ``n_tasks`` arguments of a kitchen env (physics or twin), checked: the
    fixed subtasks (None: drawn at reset) and how many subtasks an episode asks for.

    Raises:
        EnvError: bad subtasks, or ``n_tasks`` outside 1..7 without fixed subtasks; the message
            starts with ``owner`` (the env's class name).
    """
    from envs.errors import EnvError

    try:
        fixed = check_tasks(tasks) if tasks is not None else None
    except ValueError as error:
        raise EnvError(f"{owner}: {error}") from None
    if fixed is None and not 1 <= n_tasks <= len(SUBTASKS):
        raise EnvError(f"{owner}: n_tasks must be in 1..{len(SUBTASKS)}")
    return fixed, len(fixed) if fixed is not None else n_tasks


def task_sequence(order: Sequence[str]) -> tuple[str, ...]:
    """The primitive sequence that does the subtasks of ``order`` one after the other."""
    return tuple(name for subtask in order for name in subtask_primitives(subtask))


def subtask_blocks(orders: Iterable[Sequence[str]]) -> tuple[tuple[str, ...], ...]:
    """The demonstrations of ``orders`` cut where the hand is back home: one sequence per
    subtask, in order (``task_sequence((subtask,))``)."""
    return tuple(task_sequence((subtask,)) for order in orders for subtask in order)


def is_valid_order(order: Sequence[str]) -> bool:
    """Whether ``order`` does no subtask twice and respects :data:`MUST_PRECEDE`."""
    position = {subtask: i for i, subtask in enumerate(order)}
    if len(position) != len(order):
        return False
    return all(
        position[first] < position[second]
        for first, second in MUST_PRECEDE
        if first in position and second in position
    )


def valid_orders(tasks: Collection[str]) -> tuple[tuple[str, ...], ...]:
    """The orders in which the subtasks ``tasks`` can be done, sorted."""
    return tuple(sorted(o for o in itertools.permutations(check_tasks(tasks)) if is_valid_order(o)))


def valid_sequences(
    n_tasks: int = 4, tasks: Collection[str] | None = None
) -> tuple[tuple[str, ...], ...]:
    """The finite language of the task: every sequence that completes it from some reset.

    With ``tasks`` given, the task is that set and the language is its valid orders (at most
    ``k!``); otherwise the reset draws ``n_tasks`` of the seven subtasks and the language is every
    valid order of every such set (632 sequences for ``k = 4``, of the 840 orders without the
    hinge door's constraints; 1680 of 5040 for all seven).

    Returns:
        The sequences, sorted.
    """
    if tasks is not None:
        sets: Iterable[tuple[str, ...]] = [check_tasks(tasks)]
    elif 1 <= n_tasks <= len(SUBTASKS):
        sets = itertools.combinations(SUBTASKS, n_tasks)
    else:
        raise ValueError(f"n_tasks must be in 1..{len(SUBTASKS)}, got {n_tasks}")
    return tuple(sorted(task_sequence(order) for subset in sets for order in valid_orders(subset)))


def random_order(
    rng: np.random.Generator, n_tasks: int = 4, tasks: Collection[str] | None = None
) -> tuple[str, ...]:
    """A subtask set (``tasks``, or ``n_tasks`` drawn uniformly) in a uniform valid order."""
    subset = check_tasks(tasks) if tasks is not None else None
    if subset is None:
        picked = rng.choice(len(SUBTASKS), size=n_tasks, replace=False)
        subset = tuple(SUBTASKS[i] for i in sorted(picked))
    while True:  # rejection: uniform over the valid orders (at least 1 in 6 of all is valid)
        order = tuple(subset[i] for i in rng.permutation(len(subset)))
        if is_valid_order(order):
            return order


def sequence_order(sequence: Sequence[str]) -> tuple[str, ...] | None:
    """The subtask order a sequence does, or None if it is not a chain of subtask blocks.

    A membership test that does not enumerate: cut the sequence into blocks of five, match
    each against :func:`subtask_primitives`, and check the order (:func:`is_valid_order`).
    """
    blocks = [tuple(sequence[i : i + 5]) for i in range(0, len(sequence), 5)]
    order = []
    for block in blocks:
        subtask = PRIMITIVE_SUBTASK.get(block[0]) if block else None
        if subtask is None or block != subtask_primitives(subtask):
            return None
        order.append(subtask)
    return tuple(order) if order and is_valid_order(order) else None


def is_valid_sequence(
    sequence: Sequence[str], n_tasks: int = 4, tasks: Collection[str] | None = None
) -> bool:
    """Whether ``sequence`` is in :func:`valid_sequences` ``(n_tasks, tasks)`` (not listing it)."""
    order = sequence_order(sequence)
    if order is None:
        return False
    if tasks is not None:
        return set(order) == set(check_tasks(tasks))
    return len(order) == n_tasks


# --- feasibility -----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class KitchenHand:
    """The physical facts about the hand that decide which primitives are feasible.

    Attributes:
        place: ``"home"`` when the hand is at its home position, else the subtask whose handle
            (the kitchen's site on it, which moves with the door, knob or kettle) is nearest.
        gripper_closed: the measured finger opening is below the closed threshold.
    """

    place: str
    gripper_closed: bool


def blocked_subtasks(completed: Collection[str]) -> frozenset[str]:
    """The subtasks whose handles a completed subtask's open door blocks (:data:`MUST_PRECEDE`)."""
    return frozenset(first for first, second in MUST_PRECEDE if second in completed)


def feasible_mask(
    names: Sequence[str],
    hand: KitchenHand,
    remaining: Collection[str],
    blocked: Collection[str] = (),
) -> NDArray[np.bool_]:
    """Which primitives are feasible now (MaskablePPO's ``action_masks``).

    - ``reach_<s>``: the hand is at home, the gripper open, ``s`` is still to do and its handle
      is not blocked;
    - ``<verb>_<s>``: the hand is at ``s``, the gripper closed, and ``s`` is still to do;
    - ``retreat_<s>``: the hand is at ``s`` and the gripper open (also after ``s`` is done);
    - ``close``: the gripper is open and the hand is away from home (at some handle);
    - ``open``: the gripper is closed.

    Args:
        names: the primitive names in action order.
        hand: the hand's state.
        remaining: the subtasks asked for and not yet completed.
        blocked: subtasks whose handles are blocked (:func:`blocked_subtasks`).

    Returns:
        (len(names),) bool mask, True where the primitive is feasible.

    Raises:
        ValueError: a name none of the rules knows.
    """
    mask = np.zeros(len(names), dtype=bool)
    is_open = not hand.gripper_closed
    for index, name in enumerate(names):
        if name == "close":
            mask[index] = is_open and hand.place != HOME
        elif name == "open":
            mask[index] = hand.gripper_closed
        elif name in PRIMITIVE_SUBTASK:
            subtask = PRIMITIVE_SUBTASK[name]
            if name.startswith("reach_"):
                mask[index] = (
                    hand.place == HOME
                    and is_open
                    and subtask in remaining
                    and subtask not in blocked
                )
            elif name.startswith("retreat_"):
                mask[index] = hand.place == subtask and is_open
            else:
                mask[index] = hand.place == subtask and hand.gripper_closed and subtask in remaining
        else:
            raise ValueError(f"envs/kitchen/logic.py: no feasibility rule for {name!r}")
    return mask


# --- outcome ---------------------------------------------------------------------------------


def kitchen_outcome(
    tasks: Collection[str],
    completed_before: Collection[str],
    completed_after: Collection[str],
    hand_home_and_open: bool,
) -> Outcome:
    """Reward and ending of one primitive.

    Each asked subtask that the kitchen counts as completed during the primitive earns 1 (term
    ``"subtasks"``: the kitchen's own reward, restricted to the asked subtasks). The episode
    ends with success once every asked subtask is completed and the hand is back at home with
    the gripper open; it ends without success when the hand is home and open and every subtask
    left is blocked (the hinge cabinet was done first): then no primitive is feasible.

    Args:
        tasks: the subtasks asked for.
        completed_before: subtasks the kitchen counted as completed before the primitive.
        completed_after: likewise after it.
        hand_home_and_open: the hand is at home and the gripper open.
    """
    asked = set(tasks)
    new = (set(completed_after) - set(completed_before)) & asked
    terms = {"subtasks": float(len(new))}
    if asked <= set(completed_after) and hand_home_and_open:
        return Outcome(terms, terminated=True, success=True, reason="tasks_completed")
    if hand_home_and_open and asked - set(completed_after) <= blocked_subtasks(completed_after):
        return Outcome(terms, terminated=True, reason="blocked")
    return Outcome(terms)
