"""``MPGrammar/ToolboxAssembly-v1``: the toolbox randomised, under an assembly rule of the scene."""

from __future__ import annotations

import mujoco
import numpy as np

from envs.toolbox.env import OFF_TABLE_Z_M, SLOT_RADIUS_M, TOOLBOX_KINDS, ToolboxAssemblyEnv
from envs.toolbox.logic_v1 import toolbox_v1_outcome
from primitives.hand import GRIPPER_OPEN_M

#: The fingers are "closed" when their measured separation is below this: open, they stand at
#: ``GRIPPER_OPEN_M`` (8 cm); closed on a board 4 cm, on a screw's head 3.8 cm, on nothing 0.
CLOSED_BELOW_M = GRIPPER_OPEN_M - 0.01


class ToolboxAssemblyV1Env(ToolboxAssemblyEnv):
    """Toolbox assembly, randomised: hand four boards and four screws to a person, each screw
    after a board it can fasten.

    ## Description
    The toolbox of ``MPGrammar/ToolboxAssembly-v0`` (paper Section V-B), with its dispenser (one
    board and one screw presented at a time at their slots) and its person (who takes an item
    from the green handover tray), and three changes:

    - **Randomised situations.** Each item the dispenser presents lies uniformly within
      +-4 cm of its slot in x and y; each board is turned about the vertical uniformly within
      +-30 degrees. A primitive that acts on an item (``take_board``, ``take_screw``) is a
      contextual ProMP executed in the item's observed pose (``board.x, board.y, board.yaw``;
      ``screw.x, screw.y``; ``envs.contexts``).
    - **An assembly rule of the scene, not of the demonstrations.** A screw fastens a board the
      person already has, and each board takes one screw: a screw may be handed only while the
      person has more boards than screws. The valid orders of the eight items are the ballot
      orders, Catalan(4) = 14 of them (``envs.toolbox.logic_v1.VALID_ORDERS``), which include
      the paper's ``BSBSBSBS`` and ``BBSBSBSS`` but not ``SBSBSBSB`` (a screw first has nothing
      to fasten). ``env.unwrapped.valid_sequences()`` is the task's language: the 14 orders,
      each item handed as demonstrated (``take_K close_K give_K open_K home``), 40 primitives
      (the hand-over unit is fixed by convention: a variant that skips a ``home`` might also
      succeed in physics, but is not counted).
    - **Scene fixes.** A handover counts when the item has been released (no finger touches
      it) and rests in the zone (slower than 2 cm/s and 0.5 rad/s). The floor collides, the
      screws' heads collide (the screw grasp closes on the head), the screws have torsional and
      rolling friction (condim 6), and "closed" is read from the measured finger opening.

    Each step executes one movement primitive in MuJoCo (see v0).

    ## Action Space
    ``Discrete(9)``; action ``i`` executes ``env.unwrapped.primitive_names[i]`` (as v0):

    | Num | Primitive     | Motion                                                   |
    |-----|---------------|----------------------------------------------------------|
    | 0   | `take_board`  | arm to the presented board, hand turned with it (context) |
    | 1   | `take_screw`  | arm to the presented screw (context)                     |
    | 2   | `give_board`  | arm (with item) down over the handover tray              |
    | 3   | `give_screw`  | likewise, with the screw's grasp height                  |
    | 4   | `home`        | arm back to the home posture                             |
    | 5   | `close_board` | close the gripper (board grasp)                          |
    | 6   | `open_board`  | open the gripper (board grasp)                           |
    | 7   | `close_screw` | close the gripper (screw grasp)                          |
    | 8   | `open_screw`  | open the gripper (screw grasp)                           |

    ``action_masks()`` as v0's, with "closed" meaning a measured finger opening below 7 cm:
    ``take_*`` needs open, empty fingers and an item of that kind where the dispenser put it;
    ``give_*`` a held item; ``close_*`` open, empty fingers; ``open_*`` closed fingers;
    ``home`` always. The mask knows nothing of the rule. An infeasible primitive is a no-op
    (no physics, reward 0, ``info["feasible"]`` False; it counts towards truncation).

    ## Observation Space
    ``Box((104,), float64)``, v0's layout; ``env.unwrapped.layout[name]`` is each slice.

    | Index   | Name                 | Meaning                                                 |
    |---------|----------------------|---------------------------------------------------------|
    | 0-6     | `arm_qpos`           | arm joint positions, rad                                |
    | 7-13    | `arm_qvel`           | arm joint velocities, rad/s                             |
    | 14      | `gripper_opening`    | measured finger separation, m (0 closed .. 0.08 open)   |
    | 15      | `gripper_command`    | commanded finger separation, m                          |
    | 16-71   | `item_poses`         | 8 x (position m, quaternion w x y z) of `board_0..3`,   |
    |         |                      | `screw_0..3` (a board's yaw is in its quaternion)       |
    | 72-73   | `held`               | 1 if the gripper holds a board / a screw                |
    | 74-75   | `handed_counts`      | boards / screws handed over, divided by 4               |
    | 76-91   | `handed_sequence`    | 8 x one-hot (board, screw) of the i-th handed item      |
    | 92-93   | `supply`             | 1 if a board / a screw waits where it was presented     |
    | 94-102  | `previous_primitive` | one-hot of the previous action (all 0 after reset)      |
    | 103     | `progress`           | primitives executed / `max_primitives`                  |

    ## Rewards
    +1/8 (term ``"handover"``) for each item the person takes while the handed kinds keep the
    rule (``envs.toolbox.logic_v1.is_valid_prefix``); the item that breaks it earns 0. A complete
    assembly returns 1.

    ## Starting State
    Arm at the ``home`` keyframe, fingers open, the first board and screw at their slots
    (uniform +-4 cm in x and y, the board's yaw uniform in +-30 degrees, from the ``reset``
    seed), the others in stock; each later item is presented with the same randomisation.

    ## Episode End
    Terminated with success when all eight items are handed over keeping the rule; with failure
    when a handed item breaks the rule (``"wrong_order"``) or an item fell off the table
    (``"item_off_table"``; it rests on the floor). Truncated after ``max_primitives`` (default
    60), and at once on a MuJoCo warning or NaN (``info["sim_error"]``).

    ## Arguments
    As v0: ``gym.make("MPGrammar/ToolboxAssembly-v1", render_mode=None, max_primitives=60,
    library_path=None, width=320, height=240, camera="overview")``; the default library is the
    shipped contextual ``envs/toolbox/data/library_v1.npz``.
    """

    task = "toolbox-v1"

    def _execute(self, action: int) -> tuple[int, str]:
        # Contexts are read from body poses, which lag qpos by one physics step after
        # mj_step; recomputed here, a restored (pickled) env plans exactly the same motion.
        mujoco.mj_kinematics(self.model, self.data)
        return super()._execute(action)

    def _gripper_closed(self) -> bool:
        """The measured finger opening is below :data:`CLOSED_BELOW_M` (not the command)."""
        opening = self.data.qpos[self.scene.finger_qpos_adr].sum()
        return bool(opening < CLOSED_BELOW_M)

    def _supply(self) -> dict[str, bool]:
        """Per kind: the presented item still lies where the dispenser put it (v0 measures from
        the slot, which a +-4 cm item may be farther from than ``SLOT_RADIUS_M``)."""
        scene = self.scene
        supply = {}
        for kind in TOOLBOX_KINDS:
            offset = scene.body_position(f"{kind}_{scene.presented[kind]}")[:2]
            offset -= scene.presented_xy[kind]
            supply[kind] = bool(np.linalg.norm(offset) < SLOT_RADIUS_M)
        return supply

    def _reward(self) -> dict[str, float]:
        handed = tuple(self.scene.handed)
        lost = bool(np.any(self.data.qpos[self._item_qpos + 2] < OFF_TABLE_Z_M))
        self._outcome = toolbox_v1_outcome(self._handed_before, handed, item_lost=lost)
        self._handed_before = handed
        return dict(self._outcome.reward_terms)
