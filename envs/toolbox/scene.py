"""The toolbox scene: a dispenser of four boards and four screws, and a person taking items.

Two pieces of simulated bookkeeping run between primitives (``after_primitive``), not in physics:

- The person: an item that rests in the handover zone (over the green tray, below 10 cm) and that
  no finger touches is taken: it is moved to the next free place of the person's bin at the far
  end of the table (out of the arm's reach, at rest) and its kind is appended to ``handed``.
- The dispenser: when the item presented at a kind's slot has left the slot (is farther than
  ``SLOT_RADIUS_M`` from it), the next item of that kind (from the stock rows at the table's
  sides) is put at the slot, with the reset's jitter. With a jitter wider than the v0 scenes'
  1 cm, or objects displaced on purpose (``envs.contexts.ObjectOffsets``), an item may be put
  farther than that from the slot; then ``dispenser_from_presented`` is set and "left" is
  measured from where the item was put (the v0 rule is kept otherwise, so v0 episodes do not
  change).
  So every ``take_*`` finds its item at the same place, as a person teaching the task would set
  it up, and a single ProMP per primitive suffices.

Items waiting in the stock and items in the person's bin are out of play: their collisions are
disabled and they are gravity-compensated, so they stay where they are at no solver cost (only
the presented items, the tray and the robot make contacts). ``reset`` restores all of this.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.scenes import Scene
from envs.supply import Supply

KINDS = ("board", "screw")
ITEMS_PER_KIND = 4
ITEMS: dict[str, tuple[str, ...]] = {
    kind: tuple(f"{kind}_{i}" for i in range(ITEMS_PER_KIND)) for kind in KINDS
}
HALF_HEIGHT_M = {"board": 0.012, "screw": 0.035}
HANDOVER_CENTER = np.array([0.68, 0.0])
HANDOVER_HALF_WIDTH_M = 0.1
HANDOVER_TOP_M = 0.008
#: An item farther than this (xy) from its slot (or from where it was put) has left it.
SLOT_RADIUS_M = 0.04
#: The reset jitter of the v0 scenes; a wider one measures "left its slot" from where an item
#: was put.
V0_OBJECT_JITTER_M = 0.01
BIN_X_M = 1.06
BIN_Y_M = np.linspace(-0.35, 0.35, 2 * ITEMS_PER_KIND)


def _item(kind: str) -> Supply:
    return Supply(
        kind,
        f"take_{kind}",
        lambda scene: scene.slot_position(kind),
        lambda scene: f"{kind}_{scene.presented[kind]}",
    )


class ToolboxScene(Scene):
    """The toolbox scene (see the module docstring for the person and the dispenser).

    Attributes:
        handed: kinds ("board" / "screw") of the items the person has taken, in order.
        handed_items: body names of those items.
        presented: per kind, the index of the item currently presented at its slot.
        presented_xy: per kind, where (xy) that item was put.
        dispenser_from_presented: the dispenser measures "left its slot" from ``presented_xy``
            instead of the slot (set for a jitter above ``V0_OBJECT_JITTER_M``).
    """

    task = "toolbox"
    mjcf = Path(__file__).parent / "toolbox.xml"
    demonstration = "envs.toolbox.demonstration:scripted_motions"
    supplies = (_item("board"), _item("screw"))

    def __init__(self, object_jitter_m: float = 0.01) -> None:
        super().__init__(object_jitter_m)
        self.objects = tuple(item for kind in KINDS for item in ITEMS[kind])
        self.handed: list[str] = []
        self.handed_items: list[str] = []
        self.presented = dict.fromkeys(KINDS, 0)
        self._slots = {kind: self.model.site(f"{kind}_slot").pos[:2].copy() for kind in KINDS}
        self.presented_xy = {kind: self._slots[kind].copy() for kind in KINDS}
        self.dispenser_from_presented = object_jitter_m > V0_OBJECT_JITTER_M
        model = self.model
        self._body_ids = {item: model.body(item).id for item in self.objects}
        self._geom_ids = {
            item: np.flatnonzero(
                (model.geom_bodyid == model.body(item).id) & (model.geom_contype > 0)
            )
            for item in self.objects
        }

    def set_in_play(self, item: str, in_play: bool) -> None:
        """Enable (True) or disable the item's collisions and gravity."""
        geoms = self._geom_ids[item]
        self.model.geom_contype[geoms] = self.model.geom_conaffinity[geoms] = int(in_play)
        self.model.body_gravcomp[self._body_ids[item]] = 0.0 if in_play else 1.0

    def _reset_objects(self) -> None:
        self.handed, self.handed_items = [], []
        self.presented = dict.fromkeys(KINDS, 0)
        for item in self.objects:
            self.set_in_play(item, False)
        for kind in KINDS:
            self._present(kind)

    def _present(self, kind: str) -> None:
        item = ITEMS[kind][self.presented[kind]]
        self.set_in_play(item, True)
        xy = self._slots[kind] + self.rng.uniform(-self.object_jitter_m, self.object_jitter_m, 2)
        self.presented_xy[kind] = xy
        self.place_free_body(item, np.array([*xy, HALF_HEIGHT_M[kind]]))

    def half_height(self, kind: str) -> float:
        """Half the height of an item of ``kind``."""
        return HALF_HEIGHT_M[kind]

    def slot_position(self, kind: str) -> NDArray[np.float64]:
        """(2,) xy of the dispenser slot of ``kind``."""
        return self._slots[kind].copy()

    def in_handover_zone(self, item: str) -> bool:
        """The item is over the handover tray, below 10 cm."""
        position = self.body_position(item)
        offset = np.abs(position[:2] - HANDOVER_CENTER)
        return bool(np.all(offset < HANDOVER_HALF_WIDTH_M) and position[2] < 0.1)

    def person_can_take(self, item: str) -> bool:
        """The person would take the item if no finger touched it: it is in the handover zone."""
        return self.in_handover_zone(item)

    def after_primitive(self, name: str) -> None:
        """The person takes released items from the zone; the dispenser presents the next."""
        changed = False
        left, right = self.touched_bodies()
        for kind in KINDS:
            for item in ITEMS[kind][: self.presented[kind] + 1]:
                if item in self.handed_items or not self.person_can_take(item):
                    continue
                if self._body_ids[item] in left or self._body_ids[item] in right:
                    continue
                position = np.array([BIN_X_M, BIN_Y_M[len(self.handed)], HALF_HEIGHT_M[kind]])
                self.place_free_body(item, position)
                self.set_in_play(item, False)
                self.handed.append(kind)
                self.handed_items.append(item)
                changed = True
        for kind in KINDS:
            index = self.presented[kind]
            item = ITEMS[kind][index]
            home = self.presented_xy[kind] if self.dispenser_from_presented else self._slots[kind]
            gone = np.linalg.norm(self.body_position(item)[:2] - home) > SLOT_RADIUS_M
            if gone and index + 1 < ITEMS_PER_KIND:
                self.presented[kind] = index + 1
                self._present(kind)
                changed = True
        if changed:  # body poses for the observation; the next mj_step recomputes the rest
            mujoco.mj_kinematics(self.model, self.data)

    def is_success(self) -> bool:
        """All eight items have been handed over."""
        return len(self.handed) == len(self.objects)

    def replay_succeeded(self, sequence: tuple[str, ...]) -> bool:
        """The person took the items in the order given."""
        order = [name.removeprefix("give_") for name in sequence if name.startswith("give_")]
        return self.handed == order

    def object_displaced(self, supply: Supply, xy: NDArray[np.float64]) -> None:
        """The dispenser measures "left its slot" from where the item was put."""
        self.dispenser_from_presented = True
        self.presented_xy[supply.name] = xy
