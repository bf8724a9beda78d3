"""``MPGrammar/TicTacToeTurn-v0``: one tic-tac-toe turn of the Panda, one primitive per step."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from envs.base import ObservationLayout, PrimitiveEnv
from envs.logic import HandState, Outcome, feasible_mask
from envs.tictactoe.logic import PRIMITIVES, StoneState, tictactoe_outcome
from envs.tictactoe.observation import CELL_NAMES, STONES, encode_symbolic, observation_layout

PICKS = {"stone_near": "pick_near", "stone_far": "pick_far"}
BOARD_HALF_M = 0.135
CELL_M = 0.09
#: A stone lying flat in a cell has its centre half its height above the board top, give or
#: take this much (a stone on top of another is not in the cell).
CELL_HEIGHT_TOLERANCE_M = 0.01
#: Below this height a stone has left the table top (z = 0).
OFF_TABLE_Z_M = -0.05
#: A stone this close (xy) to where it lay at reset is still at its supply.
SUPPLY_RADIUS_M = 0.03
REST_SPEED_M_S = 0.05


class TicTacToeTurnEnv(PrimitiveEnv):
    """One tic-tac-toe turn: put a stone into a free target cell and return home.

    ## Description
    The paper's tic-tac-toe task (Lioutikov et al., Section V-A) on a simulated Franka Panda. A
    27 cm 3x3 board lies in front of the robot with two target cells, ``left`` and ``right``;
    two stones wait at the ``near`` and ``far`` supply positions. Each step executes one movement
    primitive of the task's library in MuJoCo: the primitive's ProMP conditioned on the current
    joint state, tracked by the position actuators for its duration (the hand primitives move the
    gripper likewise; the arm holds still). A valid turn, as demonstrated, is
    ``pick_X close place_Y open home``.

    ## Action Space
    ``Discrete(7)``; action ``i`` executes ``env.unwrapped.primitive_names[i]``:

    | Num | Primitive     | Motion                                     |
    |-----|---------------|--------------------------------------------|
    | 0   | `pick_near`   | arm to the stone at the near supply        |
    | 1   | `pick_far`    | arm to the stone at the far supply         |
    | 2   | `place_left`  | arm (with stone) above the `left` cell     |
    | 3   | `place_right` | arm (with stone) above the `right` cell    |
    | 4   | `home`        | arm back to the home posture               |
    | 5   | `close`       | close the gripper                          |
    | 6   | `open`        | open the gripper                           |

    ``action_masks()`` gives the physically feasible primitives (``envs.logic.feasible_mask``):
    ``pick_*`` needs an open, empty gripper and a stone at that supply; ``place_*`` needs a held
    stone; ``close`` an open, empty gripper; ``open`` a closed gripper; ``home`` is always
    feasible. The mask knows nothing of the task's order. An infeasible primitive asked for
    anyway is a no-op: no physics runs, the step still counts towards truncation, the reward is 0
    and ``info["feasible"]`` is False.

    ## Observation Space
    ``Box((49,), float64)``; ``env.unwrapped.layout[name]`` is each entry's slice. Bounds:
    +-2 pi rad, +-100 rad/s, 0..0.16 m for the gripper, +-5 m for poses, 0..1 for the symbolic
    entries (observations are clipped to them; only a broken simulation reaches them).

    | Index | Name                 | Meaning                                                   |
    |-------|----------------------|-----------------------------------------------------------|
    | 0-6   | `arm_qpos`           | arm joint positions, rad                                  |
    | 7-13  | `arm_qvel`           | arm joint velocities, rad/s                               |
    | 14    | `gripper_opening`    | measured finger separation, m (0 closed .. 0.08 open)     |
    | 15    | `gripper_command`    | commanded finger separation, m                            |
    | 16-22 | `stone_near_pose`    | near stone: position (m, world) and quaternion (w x y z)  |
    | 23-29 | `stone_far_pose`     | far stone: likewise                                       |
    | 30-31 | `held`               | 1 if the gripper holds the near / far stone               |
    | 32-40 | `occupied_cells`     | 1 if a stone lies flat in board cell i (row-major over    |
    |       |                      | board x then y; 5 is `left`, 3 is `right`)                |
    | 41-47 | `previous_primitive` | one-hot of the previous action (all 0 after reset)        |
    | 48    | `progress`           | primitives executed / `max_primitives`                    |

    ## Rewards
    +1 (term ``"turn"``) when, after a primitive, a stone rests (speed < 5 cm/s, not held) in a
    target cell that was free at reset, the gripper is open and holds nothing, and the arm is at
    home (the point between the fingers within 5 cm of its position in the home keyframe);
    0 otherwise. The terms are in
    ``info["reward_terms"]``.

    ## Starting State
    Arm at the ``home`` keyframe, gripper open, both stones at their supply positions jittered
    uniformly by +-1 cm with a random yaw (from the ``reset`` seed); both target cells free.

    ## Episode End
    Terminated with +1 on a valid turn (``info["is_success"]``); terminated with 0 when a stone
    falls off the table or comes to rest outside the board after leaving its supply
    (``info["reason"]``). Truncated after ``max_primitives`` primitives (default 10), and at
    once when the simulation becomes unstable (a MuJoCo warning or NaN; ``info["sim_error"]``).

    ## Arguments
    ``gym.make("MPGrammar/TicTacToeTurn-v0", render_mode=None, max_primitives=10,
    library_path=None, width=320, height=240, camera="overview")``: ``render_mode`` ``None`` or
    ``"rgb_array"``; ``library_path`` another primitive library (default: the shipped
    ``envs/tictactoe/data/library.npz``, loaded once per process); ``width``/``height``/``camera``
    of ``render()`` (``camera`` a scene camera, ``"overview"``, or ``"closeup"``, a free camera
    nearer to the task). ``info`` of ``step`` holds ``primitive``, ``feasible``, ``physics_steps``,
    ``reward_terms``, ``is_success``, ``reason`` and ``action_mask``.
    """

    task = "tictactoe"
    primitive_order = PRIMITIVES
    default_max_primitives = 10
    closeup_lookat = (0.45, -0.1, 0.2)
    task_state_attributes = ("_supply_xy", "_free_targets", "_outcome")

    def _observation_layout(self) -> ObservationLayout:
        return observation_layout()

    def _init_task(self) -> None:
        model = self.model
        self._stone_qpos = [model.jnt_qposadr[model.body(s).jntadr[0]] for s in STONES]
        self._stone_dof = [model.jnt_dofadr[model.body(s).jntadr[0]] for s in STONES]
        self._board_id = model.body("board").id
        board_geom = model.geom("board")
        stone_half_height = model.geom(STONES[0]).size[1]
        self._flat_height = board_geom.pos[2] + board_geom.size[2] + stone_half_height
        self._supply_xy = np.zeros((len(STONES), 2))
        self._free_targets: tuple[str, ...] = ("left", "right")

    def _reset_task(self) -> None:
        for i, adr in enumerate(self._stone_qpos):
            self._supply_xy[i] = self.data.qpos[adr : adr + 2]
        occupied = {self._cell(i) for i in range(len(STONES))}
        self._free_targets = tuple(c for c in ("left", "right") if c not in occupied)
        self._outcome = Outcome()

    def _cell(self, stone: int) -> str | None:
        """The board cell in which stone ``stone`` lies flat, or None."""
        adr = self._stone_qpos[stone]
        offset = self.data.qpos[adr : adr + 3] - self.data.xpos[self._board_id]
        if abs(offset[2] - self._flat_height) > CELL_HEIGHT_TOLERANCE_M:
            return None
        if abs(offset[0]) >= BOARD_HALF_M or abs(offset[1]) >= BOARD_HALF_M:
            return None
        row, col = ((offset[:2] + BOARD_HALF_M) // CELL_M).astype(int)
        return CELL_NAMES[3 * min(row, 2) + min(col, 2)]

    def _held(self) -> list[bool]:
        held = self.scene.held_object()
        return [held == stone for stone in STONES]

    def _stone_states(self) -> list[StoneState]:
        held = self._held()
        states = []
        for i, adr in enumerate(self._stone_qpos):
            position = self.data.qpos[adr : adr + 3]
            dof = self._stone_dof[i]
            states.append(
                StoneState(
                    cell=self._cell(i),
                    on_table=bool(position[2] > OFF_TABLE_Z_M),
                    at_rest=bool(np.linalg.norm(self.data.qvel[dof : dof + 3]) < REST_SPEED_M_S),
                    held=held[i],
                    at_supply=bool(
                        np.linalg.norm(position[:2] - self._supply_xy[i]) < SUPPLY_RADIUS_M
                    ),
                )
            )
        return states

    def _reward(self) -> dict[str, float]:
        stones = self._stone_states()
        hand_open = not self._gripper_closed() and not any(s.held for s in stones)
        self._outcome = tictactoe_outcome(stones, self._free_targets, hand_open, self._at_home())
        return dict(self._outcome.reward_terms)

    def _feasible(self) -> NDArray[np.bool_]:
        stones = self._stone_states()
        hand = HandState(self._gripper_closed(), any(s.held for s in stones))
        supply = {
            PICKS[name]: stone.at_supply and stone.on_table
            for name, stone in zip(STONES, stones, strict=True)
        }
        return feasible_mask(self.primitive_names, hand, supply)

    def _get_obs(self) -> NDArray[np.float64]:
        cells = [self._cell(i) for i in range(len(STONES))]
        obs = encode_symbolic(self.layout, self.scene.held_object(), cells)
        self._robot_obs(obs)
        for name, adr in zip(STONES, self._stone_qpos, strict=True):
            obs[self.layout[f"{name}_pose"]] = self.data.qpos[adr : adr + 7]
        return obs
