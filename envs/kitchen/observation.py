"""The observation of the kitchen task, shared by the physics env and its twin.

Pure numpy and Gymnasium (no MuJoCo, no gymnasium-robotics): ``envs.kitchen.env`` and
``envs.kitchen.twin`` build their observation space from :func:`observation_layout` and write
their symbolic fields with :func:`encode_symbolic`, each from the facts it reads (the kitchen's
state, or the twin's symbolic state).
"""

from __future__ import annotations

from collections.abc import Collection

import numpy as np
from numpy.typing import NDArray

from envs.kitchen.logic import HOME, KITCHEN_PRIMITIVES, SUBTASKS
from envs.layout import ObservationLayout, flag_field, robot_fields

#: Bounds of the kitchen's object joints in the observation (hinges in rad, slides in m, the
#: kettle's position in m and its quaternion).
OBJECT_BOUND = 5.0
N_OBJECT_QPOS = 21

SYMBOLIC_FIELDS: tuple[str, ...] = (
    "hand_place",
    "tasks",
    "completed",
    "previous_primitive",
    "progress",
)
"""The fields the twin fills."""


def observation_layout() -> ObservationLayout:
    """The 83 entries of ``MPGrammar/KitchenPrimitives-v0``'s observation (its docstring)."""
    return ObservationLayout(
        [
            *robot_fields(),
            ("object_qpos", N_OBJECT_QPOS, -OBJECT_BOUND, OBJECT_BOUND),
            flag_field("hand_place", 1 + len(SUBTASKS)),
            flag_field("tasks", len(SUBTASKS)),
            flag_field("completed", len(SUBTASKS)),
            flag_field("previous_primitive", len(KITCHEN_PRIMITIVES)),
            flag_field("progress", 1),
        ]
    )


def encode_symbolic(
    layout: ObservationLayout, place: str, tasks: Collection[str], completed: Collection[str]
) -> NDArray[np.float64]:
    """The kitchen's facts as its observation entries ``hand_place``, ``tasks`` and
    ``completed`` (the class docstring of ``KitchenPrimitivesEnv``).

    Args:
        layout: :func:`observation_layout`.
        place: where the hand is: ``HOME`` or a subtask of ``SUBTASKS`` (at its handle).
        tasks: the subtasks asked for.
        completed: the subtasks the kitchen counts as completed.

    Returns:
        (layout.size,) these entries filled, every other entry 0.
    """
    obs = np.zeros(layout.size)
    obs[layout["hand_place"].start + (HOME, *SUBTASKS).index(place)] = 1.0
    for i, subtask in enumerate(SUBTASKS):
        obs[layout["tasks"].start + i] = subtask in tasks
        obs[layout["completed"].start + i] = subtask in completed
    return obs
