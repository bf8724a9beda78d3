"""Hand primitives and the layout of the robot state shared by all primitives.

A hand primitive (the paper's ``open`` and ``close``; the toolbox's grasp-specific
``open_board``, ``close_board``, ``open_screw``, ``close_screw``) is a ProMP like an arm
primitive, over one DoF: the gripper opening. The opening is the *commanded* finger separation in
metres, the sum of the two Panda finger position-actuator targets (each in [0, 0.04]); the command
is used rather than the measured finger positions because a gripper closed on an object stalls at
the object's width, and replaying that measurement would command no grasp force.

The full robot state over which start and end distributions are kept is
``[q1, ..., q7, gripper]``: the 7 arm joint positions (rad) and the gripper opening (m).
"""

from __future__ import annotations

from typing import Literal

ARM_DOFS = 7
STATE_DIM = ARM_DOFS + 1
GRIPPER_INDEX = ARM_DOFS
GRIPPER_OPEN_M = 0.08
GRIPPER_CLOSED_M = 0.0

PrimitiveKind = Literal["arm", "hand"]

HAND_PRIMITIVE_NAMES = frozenset(
    {"open", "close", "open_board", "close_board", "open_screw", "close_screw"}
)


def primitive_kind(name: str) -> PrimitiveKind:
    """The kind of a primitive by its name: ``"hand"`` for the gripper primitives, else ``"arm"``.

    Args:
        name: the primitive's name (a grammar terminal).

    Returns:
        ``"hand"`` if ``name`` is in ``HAND_PRIMITIVE_NAMES``, otherwise ``"arm"``.
    """
    return "hand" if name in HAND_PRIMITIVE_NAMES else "arm"


def state_slice(kind: PrimitiveKind) -> slice:
    """The DoFs of the robot state that a primitive of ``kind`` moves.

    Args:
        kind: ``"arm"`` or ``"hand"``.

    Returns:
        ``slice(0, 7)`` for the arm, ``slice(7, 8)`` for the hand.
    """
    return slice(0, ARM_DOFS) if kind == "arm" else slice(GRIPPER_INDEX, STATE_DIM)
