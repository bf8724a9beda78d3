"""The observation of the toolbox assembly, shared by the physics env and its twin.

Pure numpy and Gymnasium (no MuJoCo): ``envs.toolbox.env`` and ``envs.toolbox.twin`` (v0, and
v1 by inheritance: v1 keeps v0's observation) build their observation space from
:func:`observation_layout` and write their symbolic fields with :func:`encode_symbolic`, each
from the facts it reads (the simulation, or the twin's symbolic state).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from envs.layout import ObservationLayout, flag_field, pose_field, robot_fields
from envs.toolbox.logic import ITEMS as TOOLBOX_ITEMS
from envs.toolbox.logic import KINDS as TOOLBOX_KINDS
from envs.toolbox.logic import PRIMITIVES

ITEMS_PER_KIND = TOOLBOX_ITEMS // len(TOOLBOX_KINDS)
ITEMS = tuple(f"{kind}_{i}" for kind in TOOLBOX_KINDS for i in range(ITEMS_PER_KIND))

SYMBOLIC_FIELDS: tuple[str, ...] = (
    "gripper_command",
    "held",
    "handed_counts",
    "handed_sequence",
    "supply",
    "previous_primitive",
    "progress",
)
"""The fields the twin fills (the commanded gripper opening is symbolic: open or closed)."""


def observation_layout() -> ObservationLayout:
    """The 104 entries of ``MPGrammar/ToolboxAssembly-v0``'s observation (its class docstring)."""
    n_kinds = len(TOOLBOX_KINDS)
    return ObservationLayout(
        [
            *robot_fields(),
            pose_field("item_poses", len(ITEMS)),
            flag_field("held", n_kinds),
            flag_field("handed_counts", n_kinds),
            flag_field("handed_sequence", TOOLBOX_ITEMS * n_kinds),
            flag_field("supply", n_kinds),
            flag_field("previous_primitive", len(PRIMITIVES)),
            flag_field("progress", 1),
        ]
    )


def encode_symbolic(
    layout: ObservationLayout,
    held: str | None,
    handed: Sequence[str],
    supply: Mapping[str, bool],
) -> NDArray[np.float64]:
    """The toolbox's facts as its observation entries ``held``, ``handed_counts``,
    ``handed_sequence`` and ``supply`` (the class docstring of ``ToolboxAssemblyEnv``).

    Args:
        layout: :func:`observation_layout`.
        held: the kind of the item the gripper holds, or None.
        handed: the kinds the person has taken, in order.
        supply: per kind, whether an item waits at its dispenser slot.

    Returns:
        (layout.size,) these entries filled, every other entry 0.
    """
    obs = np.zeros(layout.size)
    for k, kind in enumerate(TOOLBOX_KINDS):
        obs[layout["held"].start + k] = held == kind
        obs[layout["handed_counts"].start + k] = handed.count(kind) / ITEMS_PER_KIND
        obs[layout["supply"].start + k] = supply[kind]
    sequence = layout["handed_sequence"].start
    for i, kind in enumerate(handed[:TOOLBOX_ITEMS]):
        obs[sequence + len(TOOLBOX_KINDS) * i + TOOLBOX_KINDS.index(kind)] = 1.0
    return obs
