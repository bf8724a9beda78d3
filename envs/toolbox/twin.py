"""``MPGrammar/ToolboxAssemblySymbolic-v0`` and ``-v1``: the toolbox assembly without physics.

The state is what ``envs.toolbox.env`` reads from the simulation: where the arm is, whether the
gripper is closed, which kind of item it holds (and whether that item still lies at its slot),
how many items of each kind the dispenser has given out, and the kinds the person has taken.
Masks come from ``envs.logic.feasible_mask`` and outcomes from
``envs.toolbox.logic.toolbox_outcome`` (v1: ``envs.toolbox.logic_v1.toolbox_v1_outcome``), the
physics env's own functions.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.layout import ObservationLayout
from envs.logic import HandState, Outcome, feasible_mask
from envs.symbolic import SymbolicEnv, commanded_opening_m
from envs.toolbox.logic import KINDS, PRIMITIVES, toolbox_outcome
from envs.toolbox.logic_v1 import toolbox_v1_outcome
from envs.toolbox.observation import (
    ITEMS_PER_KIND,
    SYMBOLIC_FIELDS,
    encode_symbolic,
    observation_layout,
)

HOME, TRAY = "home", "tray"
#: Where ``take_K`` leaves the arm when it did not start at home (nor, for a board, at the
#: tray): near K's slot but not at the grasp pose (``OFF_PATH + K``), where a close grasps
#: nothing.
OFF_PATH = "off_path_"


class ToolboxAssemblySymbolicEnv(SymbolicEnv):
    """The toolbox assembly's twin: the physics env's actions, masks, rewards and observation
    space, without MuJoCo.

    ## Description
    ``MPGrammar/ToolboxAssembly-v0`` (``envs.toolbox.env.ToolboxAssemblyEnv``) with each
    primitive executed symbolically: ``take_K`` puts the arm at kind K's dispenser slot,
    ``close_*`` grasps the item at the slot the arm is at (either grasp width holds either
    kind: both close fully), but only when ``take_K`` started at home, as in every
    demonstration, or, for a board, at the tray (measured in physics: a board taken straight
    from the tray holds; a screw taken from the tray or from its slot again is pushed aside or
    dropped on the way to the tray), ``give_*`` carries the held item
    over the handover tray (``give_K`` with an item of the other kind loses it: lowered to the
    other kind's height it slips out), ``home`` goes home carrying it, ``open_*`` releases it
    where the arm is: over the tray the person takes it, at its slot (the arm never moved) it
    stays presented, anywhere else it is lost (in physics it drops on the table, where the arm
    later knocks it off: ``item_off_table``; the twin ends the episode at once). When a held
    item leaves its slot the dispenser presents the next one of its kind (four of each).

    ## Action Space
    ``Discrete(9)``, the physics env's primitives in its order (``primitive_names``).

    ## Observation Space
    The physics env's ``Box((104,), float64)``. Filled: ``gripper_command`` (0.08 m open, 0
    closed), ``held``, ``handed_counts``, ``handed_sequence``, ``supply``,
    ``previous_primitive`` and ``progress``; the joint and pose entries are 0.

    ## Rewards
    The physics env's (``toolbox_outcome``): +1/8 (term ``"handover"``) per item taken while
    the handed kinds are a prefix of a valid order.

    ## Starting State
    Arm at home, gripper open, one board and one screw presented, none handed. Nothing random.

    ## Episode End
    As in physics: terminated with success when all eight are handed in a valid order, with
    failure when the handed kinds stop being a prefix of one or an item is lost
    (``"item_off_table"``); truncated after ``max_primitives`` (default 60).

    ## Arguments
    ``gym.make("MPGrammar/ToolboxAssemblySymbolic-v0", max_primitives=60)``. ``info`` of
    ``step`` also holds ``handed`` (kinds in order), as in physics.
    """

    task = "toolbox"
    primitive_order = PRIMITIVES
    default_max_primitives = 60
    symbolic_fields = SYMBOLIC_FIELDS

    def _observation_layout(self) -> ObservationLayout:
        return observation_layout()

    def _reset_task(self, options: dict[str, Any] | None) -> None:
        self.arm = HOME
        self.gripper_closed = False
        self.held: str | None = None
        self.held_at_slot = False
        self.dispensed = dict.fromkeys(KINDS, 0)
        self.handed: list[str] = []
        self.handed_before: tuple[str, ...] = ()
        self.item_lost = False

    def _supply(self) -> dict[str, bool]:
        """Per kind: an item waits at its slot (the presented one has not left it)."""
        return {kind: self.dispensed[kind] < ITEMS_PER_KIND for kind in KINDS}

    def _move_arm(self, place: str) -> None:
        self.arm = place
        if self.held is not None and self.held_at_slot:  # the item leaves its slot
            self.held_at_slot = False
            self.dispensed[self.held] += 1

    def _apply(self, name: str) -> None:
        if name.startswith("take_"):
            kind = name.removeprefix("take_")
            self._move_arm(kind if self._take_reaches(kind) else OFF_PATH + kind)
        elif name.startswith("give_"):
            self._move_arm(TRAY)
            if self.held is not None and name != f"give_{self.held}":
                self._lose_held_item()  # lowered at the other kind's height, it slips out
        elif name == HOME:
            self._move_arm(HOME)
        elif name.startswith("close_"):
            self.gripper_closed = True
            if self.arm in KINDS and self._supply()[self.arm]:
                self.held, self.held_at_slot = self.arm, True
        elif name.startswith("open_"):
            self.gripper_closed = False
            if self.held is not None and not self.held_at_slot:
                if self.arm == TRAY:
                    self.handed.append(self.held)
                else:
                    self._lose_held_item()
            self.held, self.held_at_slot = None, False

    def _take_reaches(self, kind: str) -> bool:
        """``take_<kind>`` from where the arm is ends at the grasp pose (v0: from home, or for a
        board from the tray, as measured)."""
        return self.arm == HOME or (kind == "board" and self.arm == TRAY)

    def _lose_held_item(self) -> None:
        """The held item drops on the table away from its slot and the tray: the arm knocks it
        off the table later (measured in physics), so it counts as lost at once."""
        self.held, self.held_at_slot = None, False
        self.item_lost = True

    def _evaluate(self) -> Outcome:
        handed = tuple(self.handed)
        outcome = self._assembly_outcome(self.handed_before, handed, self.item_lost)
        self.handed_before = handed
        return outcome

    def _assembly_outcome(
        self, handed_before: tuple[str, ...], handed: tuple[str, ...], item_lost: bool
    ) -> Outcome:
        """The task's outcome of a step that took the handed kinds from ``handed_before`` to
        ``handed`` (v0: the demonstrated orders)."""
        return toolbox_outcome(handed_before, handed, item_lost=item_lost)

    def _step_info(self) -> dict[str, Any]:
        return {"handed": tuple(self.handed)}

    def _feasible(self) -> NDArray[np.bool_]:
        hand = HandState(self.gripper_closed, self.held is not None)
        supply = {f"take_{kind}": stocked for kind, stocked in self._supply().items()}
        return feasible_mask(self.primitive_names, hand, supply)

    def _symbolic_obs(self) -> NDArray[np.float64]:
        obs = encode_symbolic(self.layout, self.held, self.handed, self._supply())
        obs[self.layout["gripper_command"]] = commanded_opening_m(self.gripper_closed)
        return obs


class ToolboxAssemblyV1SymbolicEnv(ToolboxAssemblySymbolicEnv):
    """The twin of the randomised toolbox under the ballot rule: the physics env's actions,
    masks, rewards and observation space, without MuJoCo.

    ## Description
    ``MPGrammar/ToolboxAssembly-v1`` (``envs.toolbox.env_v1.ToolboxAssemblyV1Env``) executed
    symbolically as the v0 twin executes v0 (see
    :class:`ToolboxAssemblySymbolicEnv`), with v1's rule: a screw may be handed only while the
    person has more boards than screws (``envs.toolbox.logic_v1.is_valid_prefix``; the 14
    ballot orders), and v1's takes: ``take_board`` reaches the board from wherever the arm is
    but the board's own slot, ``take_screw`` the screw from home only (v0: both from home, a
    board also from the tray). These takes were measured in v1 physics (how often the item
    taken from elsewhere than home is handed over; the README's "PPO in the physics-free twins"
    gives the counts): the twin grants a take that physics completes in at least 90% of the
    resets and denies the others, which physics completes in at most about 70%: a policy that
    takes a screw so in every episode succeeds in at most that many of them in physics, so
    denying the take should not raise the twin's decisions to 90% above physics'. (A twin that
    granted every take but the own-slot one trained policies that chained screws from the tray
    and nearly always failed in physics.) What else v1
    changes in physics leaves the symbolic state as it is: the items' randomised poses and the
    board's yaw (the twin has no poses; the contextual picks reach the item wherever it lies),
    "closed" read from the measured fingers (closed on a board, a screw's head or nothing, the
    fingers stand below 7 cm, so a close is a close), a handover counted when the released
    item rests in the zone (the twin's ``open_*`` over the tray), and the collision floor (an
    item that falls rests on it: ``item_off_table``).

    ## Action Space
    ``Discrete(9)``, the physics env's primitives in its order (``primitive_names``).

    ## Observation Space
    The physics env's ``Box((104,), float64)`` (v0's layout). Filled: ``gripper_command``
    (0.08 m open, 0 closed), ``held``, ``handed_counts``, ``handed_sequence``, ``supply``,
    ``previous_primitive`` and ``progress``; the joint and pose entries are 0.

    ## Rewards
    The physics env's (``toolbox_v1_outcome``): +1/8 (term ``"handover"``) per item taken while
    the handed kinds keep the rule.

    ## Starting State
    Arm at home, gripper open, one board and one screw presented, none handed. Nothing random
    (the physics env's randomness is in the items' poses only).

    ## Episode End
    As in physics: terminated with success when all eight are handed keeping the rule, with
    failure when a handed item breaks it (``"wrong_order"``) or an item is lost
    (``"item_off_table"``); truncated after ``max_primitives`` (default 60).

    ## Arguments
    ``gym.make("MPGrammar/ToolboxAssemblySymbolic-v1", max_primitives=60)``. ``info`` of
    ``step`` also holds ``handed`` (kinds in order), as in physics.
    """

    task = "toolbox-v1"

    def _take_reaches(self, kind: str) -> bool:
        """v1's ``take_board`` reaches the board from anywhere but its own slot, ``take_screw``
        the screw from home only (as measured: see the class docstring)."""
        if kind == "board":
            return self.arm not in (kind, OFF_PATH + kind)
        return self.arm == HOME

    def _assembly_outcome(
        self, handed_before: tuple[str, ...], handed: tuple[str, ...], item_lost: bool
    ) -> Outcome:
        return toolbox_v1_outcome(handed_before, handed, item_lost=item_lost)
