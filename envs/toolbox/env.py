"""``MPGrammar/ToolboxAssembly-v0``: hand boards and screws to a person in a valid order."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from envs.base import ObservationLayout, PrimitiveEnv
from envs.logic import HandState, Outcome, feasible_mask
from envs.toolbox.logic import KINDS as TOOLBOX_KINDS
from envs.toolbox.logic import PRIMITIVES, toolbox_outcome
from envs.toolbox.observation import ITEMS, encode_symbolic, observation_layout

TAKES = {"board": "take_board", "screw": "take_screw"}
#: Below this height an item has left the table top (z = 0).
OFF_TABLE_Z_M = -0.05
#: An item this close (xy) to its dispenser slot is still there to be taken.
SLOT_RADIUS_M = 0.04


class ToolboxAssemblyEnv(PrimitiveEnv):
    """Toolbox assembly: hand boards and screws to a person in one of the demonstrated orders.

    ## Description
    The paper's toolbox task (Lioutikov et al., Section V-B) on a simulated Franka Panda. A
    dispenser presents one board and one screw at a time at fixed slots (the next item of a kind
    appears when the presented one has left its slot; four of each). A simulated person takes an
    item that the gripper has released over the green handover tray: after each primitive, a
    released item resting in the zone is moved to the person's bin, out of reach. Each step
    executes one movement primitive in MuJoCo: its ProMP conditioned on the current joint state,
    tracked by the position actuators for its duration (hand primitives move the gripper; the arm
    holds still). Handing one item over, as demonstrated, is ``take_K close_K give_K open_K home``
    for a kind ``K``.

    ## Action Space
    ``Discrete(9)``; action ``i`` executes ``env.unwrapped.primitive_names[i]``:

    | Num | Primitive     | Motion                                          |
    |-----|---------------|-------------------------------------------------|
    | 0   | `take_board`  | arm to the board presented at its slot          |
    | 1   | `take_screw`  | arm to the screw presented at its slot          |
    | 2   | `give_board`  | arm (with item) down over the handover tray     |
    | 3   | `give_screw`  | likewise, with the screw's grasp height         |
    | 4   | `home`        | arm back to the home posture                    |
    | 5   | `close_board` | close the gripper (board grasp)                 |
    | 6   | `open_board`  | open the gripper (board grasp)                  |
    | 7   | `close_screw` | close the gripper (screw grasp)                 |
    | 8   | `open_screw`  | open the gripper (screw grasp)                  |

    ``action_masks()`` gives the physically feasible primitives (``envs.logic.feasible_mask``):
    ``take_*`` needs an open, empty gripper and an item of that kind at its slot; ``give_*`` a
    held item; ``close_*`` an open, empty gripper; ``open_*`` a closed gripper; ``home`` is
    always feasible. The mask knows nothing of the valid orders. An infeasible primitive asked
    for anyway is a no-op: no physics runs, the step still counts towards truncation, the
    reward is 0 and ``info["feasible"]`` is False.

    ## Observation Space
    ``Box((104,), float64)``; ``env.unwrapped.layout[name]`` is each entry's slice. Bounds:
    +-2 pi rad, +-100 rad/s, 0..0.16 m for the gripper, +-5 m for poses, 0..1 for the symbolic
    entries (observations are clipped to them; only a broken simulation reaches them).

    | Index   | Name                 | Meaning                                                 |
    |---------|----------------------|---------------------------------------------------------|
    | 0-6     | `arm_qpos`           | arm joint positions, rad                                |
    | 7-13    | `arm_qvel`           | arm joint velocities, rad/s                             |
    | 14      | `gripper_opening`    | measured finger separation, m (0 closed .. 0.08 open)   |
    | 15      | `gripper_command`    | commanded finger separation, m                          |
    | 16-71   | `item_poses`         | 8 x (position m, quaternion w x y z) of `board_0..3`,   |
    |         |                      | `screw_0..3` (stock, slot, gripper or the person's bin) |
    | 72-73   | `held`               | 1 if the gripper holds a board / a screw                |
    | 74-75   | `handed_counts`      | boards / screws handed over, divided by 4               |
    | 76-91   | `handed_sequence`    | 8 x one-hot (board, screw) of the i-th handed item, in  |
    |         |                      | order (0 0 for items not yet handed): the three orders  |
    |         |                      | share count vectors (B S vs S B), so counts alone would |
    |         |                      | not make the state Markov                               |
    | 92-93   | `supply`             | 1 if a board / a screw waits at its dispenser slot      |
    | 94-102  | `previous_primitive` | one-hot of the previous action (all 0 after reset)      |
    | 103     | `progress`           | primitives executed / `max_primitives`                  |

    ## Rewards
    +1/8 (term ``"handover"``) for each item the person takes while the sequence of handed kinds
    is still a prefix of a valid order: B S B S B S B S, S B S B S B S B or B B S B S B S S
    (``envs.toolbox.logic.VALID_ORDERS``); the item that breaks every valid order earns 0. A
    complete valid assembly thus returns 1. The terms are in ``info["reward_terms"]``.

    ## Starting State
    Arm at the ``home`` keyframe, gripper open, the first board and screw at their slots
    (jittered uniformly by +-1 cm from the ``reset`` seed), the others in stock, none handed.

    ## Episode End
    Terminated with success when all eight items are handed over in a valid order
    (``info["is_success"]``); terminated with failure when the handed sequence stops being a
    prefix of a valid order, or an item falls off the table (``info["reason"]``). Truncated after
    ``max_primitives`` primitives (default 60), and at once when the simulation becomes unstable
    (a MuJoCo warning or NaN; ``info["sim_error"]``).

    ## Arguments
    ``gym.make("MPGrammar/ToolboxAssembly-v0", render_mode=None, max_primitives=60,
    library_path=None, width=320, height=240, camera="overview")``: ``render_mode`` ``None`` or
    ``"rgb_array"``; ``library_path`` another primitive library (default: the shipped
    ``envs/toolbox/data/library.npz``, loaded once per process); ``width``/``height``/``camera``
    of ``render()`` (``camera`` a scene camera, ``"overview"``, or ``"closeup"``, a free camera
    nearer to the task). ``info`` of ``step`` holds ``primitive``, ``feasible``, ``physics_steps``,
    ``reward_terms``, ``is_success``, ``reason``, ``handed`` (kinds in order) and
    ``action_mask``.
    """

    task = "toolbox"
    primitive_order = PRIMITIVES
    default_max_primitives = 60
    closeup_lookat = (0.6, 0.0, 0.2)
    task_state_attributes = ("_handed_before", "_outcome")
    scene_state_attributes = (
        "handed",
        "handed_items",
        "presented",
        "presented_xy",
        "dispenser_from_presented",
    )

    def _observation_layout(self) -> ObservationLayout:
        return observation_layout()

    def _init_task(self) -> None:
        model = self.model
        self._item_qpos = np.array([model.jnt_qposadr[model.body(i).jntadr[0]] for i in ITEMS])
        self._pose_index = (self._item_qpos[:, None] + np.arange(7)).ravel()
        self._slots = {kind: self.scene.slot_position(kind) for kind in TOOLBOX_KINDS}
        self._handed_before: tuple[str, ...] = ()
        self._outcome = Outcome()

    def _reset_task(self) -> None:
        self._handed_before = ()
        self._outcome = Outcome()

    def _held_kind(self) -> str | None:
        item = self.scene.held_object()
        return None if item is None else item.split("_")[0]

    def _supply(self) -> dict[str, bool]:
        """Per kind: the presented item still waits at its slot."""
        supply = {}
        for kind in TOOLBOX_KINDS:
            item = f"{kind}_{self.scene.presented[kind]}"
            offset = self.scene.body_position(item)[:2] - self._slots[kind]
            supply[kind] = bool(np.linalg.norm(offset) < SLOT_RADIUS_M)
        return supply

    def _reward(self) -> dict[str, float]:
        handed = tuple(self.scene.handed)
        positions_z = self.data.qpos[self._item_qpos + 2]
        lost = bool(np.any(positions_z < OFF_TABLE_Z_M))
        self._outcome = toolbox_outcome(self._handed_before, handed, item_lost=lost)
        self._handed_before = handed
        return dict(self._outcome.reward_terms)

    def _step_info(self) -> dict[str, object]:
        return {"handed": tuple(self.scene.handed)}

    def _feasible(self) -> NDArray[np.bool_]:
        hand = HandState(self._gripper_closed(), self._held_kind() is not None)
        supply = {TAKES[kind]: stocked for kind, stocked in self._supply().items()}
        return feasible_mask(self.primitive_names, hand, supply)

    def _get_obs(self) -> NDArray[np.float64]:
        obs = encode_symbolic(self.layout, self._held_kind(), self.scene.handed, self._supply())
        self._robot_obs(obs)
        obs[self.layout["item_poses"]] = self.data.qpos[self._pose_index]
        return obs
