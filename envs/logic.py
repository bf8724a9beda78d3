"""Symbolic task logic shared by the primitive-level tasks: outcomes and feasibility masks.

Pure Python/numpy, no MuJoCo. Each task's own rules (valid orders, what ends an episode) live in
its folder (``envs/<task>/logic.py``); the environments reduce the physical state after each
primitive to a few facts (what is held, where each object rests) and ask these functions what
the task makes of them. Success is defined by the task, never by a grammar.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class Outcome:
    """What the task makes of the state after one primitive.

    Attributes:
        reward_terms: named reward contributions; the step's reward is their sum.
        terminated: the episode ended in a terminal state of the task (success or failure).
        success: the task was achieved.
        reason: why the episode terminated (``""`` while it goes on), e.g. ``"stone_off_table"``.
    """

    reward_terms: Mapping[str, float] = field(default_factory=dict)
    terminated: bool = False
    success: bool = False
    reason: str = ""

    @property
    def reward(self) -> float:
        """The step's reward: the sum of the reward terms."""
        return float(sum(self.reward_terms.values()))


@dataclass(frozen=True, slots=True)
class HandState:
    """The physical state of the hand that decides which primitives are feasible.

    Attributes:
        gripper_closed: the gripper's command is closed (the last hand primitive was a close).
        holding: the gripper holds an object (both fingers touch it).
    """

    gripper_closed: bool
    holding: bool


def feasible_mask(
    names: Sequence[str],
    hand: HandState,
    supply: Mapping[str, bool] | None = None,
    targets: Mapping[str, bool] | None = None,
) -> NDArray[np.bool_]:
    """Which primitives are physically feasible now (MaskablePPO's ``action_masks``).

    Feasibility only, no knowledge of the task's order:

    - ``pick_*`` / ``take_*``: the gripper is open, holds nothing, and its supply has an object
      (``supply[name]``; a missing entry counts as stocked);
    - ``place_*`` / ``give_*``: the gripper holds an object and the target is free
      (``targets[name]``; a missing entry counts as free);
    - ``close*``: the gripper is open and holds nothing (no close while holding);
    - ``open*``: the gripper is closed;
    - ``home``: always.

    Args:
        names: the primitive names in action order.
        hand: the hand's state.
        supply: for each ``pick_*``/``take_*`` name, whether its supply still has an object.
        targets: for each ``place_*``/``give_*`` name, whether its target can take an object.

    Returns:
        (len(names),) bool mask, True where the primitive is feasible.

    Raises:
        ValueError: a name none of the rules knows.
    """
    supply = supply or {}
    targets = targets or {}
    empty_open = not hand.gripper_closed and not hand.holding
    mask = np.zeros(len(names), dtype=bool)
    for index, name in enumerate(names):
        if name.startswith(("pick_", "take_")):
            mask[index] = empty_open and supply.get(name, True)
        elif name.startswith(("place_", "give_")):
            mask[index] = hand.holding and targets.get(name, True)
        elif name.startswith("close"):
            mask[index] = empty_open
        elif name.startswith("open"):
            mask[index] = hand.gripper_closed
        elif name == "home":
            mask[index] = True
        else:
            raise ValueError(f"feasible_mask: no feasibility rule for primitive {name!r}")
    return mask
