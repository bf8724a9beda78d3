"""The observation layout of the toolbox assembly, shared by the physics env and its twin.

Pure numpy and Gymnasium (no MuJoCo): ``envs.toolbox.env`` and ``envs.toolbox.twin`` build
their observation space from :func:`observation_layout`.
"""

from __future__ import annotations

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
