"""The observation layout of the kitchen task, shared by the physics env and its twin.

Pure numpy and Gymnasium (no MuJoCo, no gymnasium-robotics): ``envs.kitchen.env`` and
``envs.kitchen.twin`` build their observation space from :func:`observation_layout`.
"""

from __future__ import annotations

from envs.kitchen.logic import KITCHEN_PRIMITIVES, SUBTASKS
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
