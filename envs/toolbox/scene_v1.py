"""The ``ToolboxAssembly-v1`` scene: the v0 toolbox, randomised, with the scene fixes of issue 12.

What differs from :class:`envs.toolbox.scene.ToolboxScene` (whose dispenser and person it keeps):

- ``toolbox_v1.xml``: a collision floor (what falls off the table rests on it instead of falling
  for ever), screw heads that collide, and condim 6 (torsional and rolling friction) on the
  screws, so a tipped screw comes to rest instead of rolling on.
- Every item the dispenser presents lies uniformly within +-``object_jitter_m`` (default 4 cm)
  of its slot in x and y, and a board is turned about the vertical uniformly within
  +-``yaw_jitter_rad`` (default 30 degrees).
- The person takes an item only when it has been released (no finger touches it) and rests in
  the handover zone (speed below :data:`REST_SPEED_M_S`, turn rate below
  :data:`REST_ANGULAR_SPEED`).
- The board's context holds its yaw (``board.yaw``), so ``take_board`` turns the hand with it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from envs.supply import Supply
from envs.toolbox.scene import HALF_HEIGHT_M, ITEMS, ToolboxScene

#: The v1 randomisation of the presented items.
V1_OBJECT_JITTER_M = 0.04
V1_YAW_JITTER_RAD = float(np.deg2rad(30.0))
#: An item slower than this (and turning slower than the next) is at rest.
REST_SPEED_M_S = 0.02
REST_ANGULAR_SPEED = 0.5


def _item(kind: str, with_yaw: bool) -> Supply:
    return Supply(
        kind,
        f"take_{kind}",
        lambda scene: scene.slot_position(kind),
        lambda scene: f"{kind}_{scene.presented[kind]}",
        with_yaw,
    )


class ToolboxSceneV1(ToolboxScene):
    """The v1 toolbox scene (see the module docstring).

    Args:
        object_jitter_m: half-width of the uniform xy jitter of each presented item.
        yaw_jitter_rad: half-width of the uniform yaw of each presented board.
    """

    task = "toolbox-v1"
    mjcf = Path(__file__).parent / "toolbox_v1.xml"
    demonstration = "envs.toolbox.demonstration:scripted_motions_v1"
    supplies = (_item("board", True), _item("screw", False))

    def __init__(
        self,
        object_jitter_m: float = V1_OBJECT_JITTER_M,
        yaw_jitter_rad: float = V1_YAW_JITTER_RAD,
    ) -> None:
        self.yaw_jitter_rad = yaw_jitter_rad
        super().__init__(object_jitter_m)
        self.dispenser_from_presented = True  # items are put anywhere within the jitter
        model = self.model
        self._dof = {
            item: int(model.jnt_dofadr[model.body(item).jntadr[0]]) for item in self.objects
        }

    def _present(self, kind: str) -> None:
        item = ITEMS[kind][self.presented[kind]]
        self.set_in_play(item, True)
        jitter = self.object_jitter_m
        xy = self._slots[kind] + self.rng.uniform(-jitter, jitter, 2)
        yaw = self.rng.uniform(-self.yaw_jitter_rad, self.yaw_jitter_rad) if kind == "board" else 0
        self.presented_xy[kind] = xy
        self.place_free_body(item, np.array([*xy, HALF_HEIGHT_M[kind]]), float(yaw))

    def at_rest(self, item: str) -> bool:
        """The item moves slower than :data:`REST_SPEED_M_S` and turns slower than
        :data:`REST_ANGULAR_SPEED`."""
        velocity = self.data.qvel[self._dof[item] : self._dof[item] + 6]
        return bool(
            np.linalg.norm(velocity[:3]) < REST_SPEED_M_S
            and np.linalg.norm(velocity[3:]) < REST_ANGULAR_SPEED
        )

    def person_can_take(self, item: str) -> bool:
        """The item rests in the handover zone."""
        return self.in_handover_zone(item) and self.at_rest(item)
