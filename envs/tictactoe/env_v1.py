"""``MPGrammar/TicTacToeTurn-v1``: a tic-tac-toe turn on the full board, in random situations."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from envs.base import PrimitiveEnv
from envs.layout import ObservationLayout
from envs.logic import HandState, feasible_mask
from envs.tictactoe.logic import CELLS, PRIMITIVES_V1, SOURCES, StoneState, tictactoe_v1_outcome
from envs.tictactoe.observation import encode_symbolic_v1, observation_layout_v1
from envs.tictactoe.scene import TicTacToeV1Scene

#: Below this height a stone has left the table top (z = 0).
OFF_TABLE_Z_M = -0.05
#: A stone that is not the robot's to move is undisturbed while it stays this close (xy) to
#: where it lay at reset (a board stone must also stay flat in its cell).
UNDISTURBED_RADIUS_M = 0.03
REST_SPEED_M_S = 0.05


class TicTacToeTurnV1Env(PrimitiveEnv):
    """One tic-tac-toe turn on the full 3x3 board, from a random situation.

    ## Description
    The tic-tac-toe turn of ``MPGrammar/TicTacToeTurn-v0`` made a task that needs a grammar: the
    robot may put a stone into any of the nine cells of the 27 cm board, and the situation at
    reset decides which turns are possible. Two sources, ``near`` (0.35, -0.32) and ``far``
    (0.6, -0.32), may each hold one of the robot's red stones; blue stones of earlier moves take
    0-6 cells. The rules:

    - a turn moves one red stone from a source into a cell that was free at reset and returns the
      arm home with the hand open: ``pick_S close place_C open home`` for a stocked source ``S``
      and a free cell ``C``; these 18 sequences are the task's language
      (``env.unwrapped.valid_sequences()``);
    - the blue stones and the spare stones must not be moved.

    Each step executes one movement primitive in MuJoCo (as in v0). The picks are contextual
    ProMPs: conditioned on the observed position of the stone they pick (``envs.contexts``) on
    top of the current joint state; the other primitives' targets do not move.

    ## Action Space
    ``Discrete(14)``; action ``i`` executes ``env.unwrapped.primitive_names[i]``:

    | Num | Primitive     | Motion                                          |
    |-----|---------------|-------------------------------------------------|
    | 0   | `pick_near`   | open hand to the stone lying at the near source |
    | 1   | `pick_far`    | open hand to the stone lying at the far source  |
    | 2   | `place_cell0` | arm (with stone) down onto cell 0               |
    | 3   | `place_cell1` | arm (with stone) down onto cell 1               |
    | 4   | `place_cell2` | arm (with stone) down onto cell 2               |
    | 5   | `place_cell3` | arm (with stone) down onto cell 3               |
    | 6   | `place_cell4` | arm (with stone) down onto cell 4               |
    | 7   | `place_cell5` | arm (with stone) down onto cell 5               |
    | 8   | `place_cell6` | arm (with stone) down onto cell 6               |
    | 9   | `place_cell7` | arm (with stone) down onto cell 7               |
    | 10  | `place_cell8` | arm (with stone) down onto cell 8               |
    | 11  | `home`        | lift, then back to the home posture             |
    | 12  | `close`       | close the gripper                               |
    | 13  | `open`        | open the gripper                                |

    Cells are row-major over (board x, board y), 9 cm apart: ``cell0`` at (0.41, -0.09) nearest
    the robot on its right, ``cell4`` the centre (0.5, 0), ``cell8`` at (0.59, 0.09).

    ``action_masks()`` is read from the physical state: ``pick_S`` needs fingers measured open,
    nothing held and a stone lying at source ``S`` (within 6.5 cm of its nominal place on each
    axis); ``place_C`` needs a held stone and no other stone on the board above cell ``C``;
    ``close`` open, empty fingers; ``open`` fingers measured closed (below 90% of fully open);
    ``home`` is always feasible. An infeasible primitive asked for is a no-op (as in v0).

    ## Observation Space
    ``Box((100,), float64)``; ``env.unwrapped.layout[name]`` is each entry's slice:

    | Index | Name                 | Meaning                                                 |
    |-------|----------------------|---------------------------------------------------------|
    | 0-6   | `arm_qpos`           | arm joint positions, rad                                |
    | 7-13  | `arm_qvel`           | arm joint velocities, rad/s                             |
    | 14    | `gripper_opening`    | measured finger separation, m (0 closed .. 0.08 open)   |
    | 15    | `gripper_command`    | commanded finger separation, m                          |
    | 16-71 | `stone_poses`        | 8 stones (`stone_near`, `stone_far`, `board_stone0..5`): |
    |       |                      | position (m) and quaternion (w x y z) each              |
    | 72-73 | `held`               | 1 if the gripper holds the near / far stone             |
    | 74-75 | `stocked_sources`    | 1 if a stone lies at the near / far source              |
    | 76-84 | `occupied_cells`     | 1 if a stone lies flat in cell i                        |
    | 85-98 | `previous_primitive` | one-hot of the previous action (all 0 after reset)      |
    | 99    | `progress`           | primitives executed / `max_primitives`                  |

    ## Rewards
    +1 (term ``"turn"``) when, after a primitive, a red stone that lay at a source at reset
    rests (speed < 5 cm/s, not held) flat in a cell that was free at reset, the fingers are
    measured open and hold nothing, and the hand is within 5 cm of its home position; 0
    otherwise.

    ## Starting State
    Arm at ``home``, gripper open. From the ``reset`` seed: which sources hold a stone (each of
    near only, far only, both with probability 1/3), each such stone uniformly within +-5 cm of
    its source on each axis with a uniformly random yaw; the number of taken cells (0-6,
    uniformly) and which cells (uniformly), each taken by a blue stone lying flat within +-1 cm
    of the cell's centre. Stones not in play wait at rest in a spare row at y = 0.6 m.

    ## Episode End
    Terminated with +1 on a valid turn. Terminated with 0 when a stone falls off the table
    (``stone_off_table``), a red stone that left its source comes to rest outside the cells or
    on another stone (``stone_outside_board``), or a blue or spare stone comes to rest away from
    where it lay (``stone_disturbed``); ``info["reason"]``. Truncated after ``max_primitives``
    (default 10) primitives, and at once on a MuJoCo warning or NaN (``info["sim_error"]``).

    ## Arguments
    As v0: ``gym.make("MPGrammar/TicTacToeTurn-v1", render_mode=None, max_primitives=10,
    library_path=None, width=320, height=240, camera="overview")``; the default library is the
    shipped contextual ``envs/tictactoe/data/library_v1.npz``.
    """

    task = "tictactoe-v1"
    primitive_order = PRIMITIVES_V1
    default_max_primitives = 10
    closeup_lookat = (0.45, -0.1, 0.2)
    closed_from_fingers = True
    task_state_attributes = ("_reset_xy", "_reset_cells", "_robot", "_free_cells", "_outcome")
    scene_state_attributes = ("stocked_at_reset", "taken_at_reset")
    scene: TicTacToeV1Scene

    def _observation_layout(self) -> ObservationLayout:
        return observation_layout_v1()

    def _init_task(self) -> None:
        model = self.model
        stones = self.scene.objects
        joints = [model.body(stone).jntadr[0] for stone in stones]
        self._qpos_adr = [int(model.jnt_qposadr[j]) for j in joints]
        self._dof_adr = [int(model.jnt_dofadr[j]) for j in joints]
        self._reset_xy = np.zeros((len(stones), 2))
        self._reset_cells: list[str | None] = [None] * len(stones)
        self._robot = [False] * len(stones)
        self._free_cells: tuple[str, ...] = CELLS

    def _reset_task(self) -> None:
        scene = self.scene
        for i, adr in enumerate(self._qpos_adr):
            self._reset_xy[i] = self.data.qpos[adr : adr + 2]
        self._reset_cells = [scene.stone_cell(stone) for stone in scene.objects]
        at_source = {scene.stone_at_source(source) for source in SOURCES}
        self._robot = [stone in at_source for stone in scene.objects]
        self._free_cells = tuple(c for c in CELLS if not scene.cell_taken(c))
        self._outcome = tictactoe_v1_outcome([], [], (), False, False)

    def _stone_states(self) -> tuple[list[StoneState], list[StoneState]]:
        """(robot stones, other stones): the facts of the outcome."""
        scene = self.scene
        held = scene.held_object()
        robot: list[StoneState] = []
        others: list[StoneState] = []
        for i, stone in enumerate(scene.objects):
            position = self.data.qpos[self._qpos_adr[i] : self._qpos_adr[i] + 3]
            dof = self._dof_adr[i]
            cell = scene.stone_cell(stone)
            near = bool(np.linalg.norm(position[:2] - self._reset_xy[i]) < UNDISTURBED_RADIUS_M)
            in_place = near and (self._reset_cells[i] is None or cell == self._reset_cells[i])
            state = StoneState(
                cell=cell,
                on_table=bool(position[2] > OFF_TABLE_Z_M),
                at_rest=bool(np.linalg.norm(self.data.qvel[dof : dof + 3]) < REST_SPEED_M_S),
                held=held == stone,
                at_supply=in_place,
            )
            (robot if self._robot[i] else others).append(state)
        return robot, others

    def _reward(self) -> dict[str, float]:
        robot, others = self._stone_states()
        hand_open = not self._gripper_closed() and self.scene.held_object() is None
        self._outcome = tictactoe_v1_outcome(
            robot, others, self._free_cells, hand_open, self._at_home()
        )
        return dict(self._outcome.reward_terms)

    def _feasible(self) -> NDArray[np.bool_]:
        scene = self.scene
        held = scene.held_object()
        hand = HandState(self._gripper_closed(), held is not None)
        supply = {f"pick_{s}": scene.stone_at_source(s) is not None for s in SOURCES}
        targets = {f"place_{c}": not scene.cell_taken(c, held) for c in CELLS}
        return feasible_mask(self.primitive_names, hand, supply, targets)

    def _get_obs(self) -> NDArray[np.float64]:
        scene = self.scene
        stocked = [s for s in SOURCES if scene.stone_at_source(s) is not None]
        cells = [scene.stone_cell(stone) for stone in scene.objects]
        obs = encode_symbolic_v1(self.layout, scene.held_object(), stocked, cells)
        self._robot_obs(obs)
        poses = obs[self.layout["stone_poses"]].reshape(-1, 7)
        for i, adr in enumerate(self._qpos_adr):
            poses[i] = self.data.qpos[adr : adr + 7]
        obs[self.layout["stone_poses"]] = poses.ravel()
        return obs
