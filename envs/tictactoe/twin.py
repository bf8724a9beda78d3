"""``MPGrammar/TicTacToeTurnSymbolic-v0``: the tic-tac-toe turn without physics (``envs.symbolic``).

The state is what ``envs.tictactoe.env`` reads from the simulation: where the arm is, whether
the gripper is closed, which stone it holds, and where each stone lies (at its supply, held, in
a board cell, or elsewhere). Masks come from ``envs.logic.feasible_mask`` and outcomes from
``envs.tictactoe.logic.tictactoe_outcome``, the physics env's own functions.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.layout import ObservationLayout
from envs.logic import Outcome
from envs.tictactoe.logic import PRIMITIVES, TARGETS, StoneState, tictactoe_outcome
from envs.tictactoe.observation import (
    CELL_NAMES,
    STONES,
    SYMBOLIC_FIELDS,
    encode_symbolic,
    observation_layout,
)
from envs.tictactoe.twin_stones import CARRIED, HOME, OFF_BOARD, SUPPLY, StoneTwin

#: Where a stone can be, besides at its supply, carried or off the board (``twin_stones``): in a
#: board cell (its name) or on top of another stone.
STACKED = "stacked"
#: The board cell a stone released at home lands in (the home pose holds the hand above it; in
#: physics the stone landed there in most resets measured, see the README's "PPO in the
#: physics-free twins").
HOME_DROP_CELL = "cell1"
#: The stone each ``pick_*`` goes to.
PICKED = {"pick_near": 0, "pick_far": 1}


class TicTacToeTurnSymbolicEnv(StoneTwin):
    """The tic-tac-toe turn's twin: the physics env's actions, masks, rewards and observation
    space, without MuJoCo.

    ## Description
    ``MPGrammar/TicTacToeTurn-v0`` (``envs.tictactoe.env.TicTacToeTurnEnv``) with each primitive
    executed symbolically: ``pick_X`` puts the arm at stone X's supply, ``close`` grasps the
    stone the arm is at (if it is still at its supply), ``place_Y`` carries the held stone
    above cell Y, ``home`` goes home (carrying what is held), ``open`` releases the held stone
    where the arm is: in cell Y (on top of a stone if one lies there), back at its supply (the
    arm has not moved), or, released at home, in the board cell below the home pose
    (``cell1``, as measured in physics). A stone lowered into a cell by ``place_*`` counts as
    occupying it while still held, as in physics.

    ## Action Space
    ``Discrete(7)``, the physics env's primitives in its order (``primitive_names``).

    ## Observation Space
    The physics env's ``Box((49,), float64)``. Filled: ``gripper_command`` (0.08 m open, 0
    closed), ``held``, ``occupied_cells``, ``previous_primitive`` and ``progress``; the joint
    and pose entries are 0.

    ## Rewards
    The physics env's (``tictactoe_outcome``): +1 (term ``"turn"``) for a valid turn.

    ## Starting State
    Arm at home, gripper open, both stones at their supply, both targets free. Nothing random.

    ## Episode End
    As in physics: terminated on a valid turn (success) or a stone at rest outside the board
    after leaving its supply (``"stone_outside_board"``); truncated after ``max_primitives``
    (default 10).

    ## Arguments
    ``gym.make("MPGrammar/TicTacToeTurnSymbolic-v0", max_primitives=10)``.
    """

    task = "tictactoe"
    primitive_order = PRIMITIVES
    default_max_primitives = 10
    symbolic_fields = SYMBOLIC_FIELDS
    picks = PICKED

    def _observation_layout(self) -> ObservationLayout:
        return observation_layout()

    def _initial_stones(self) -> list[str]:
        return [SUPPLY] * len(STONES)

    def _reset_task(self, options: dict[str, Any] | None) -> None:
        super()._reset_task(options)
        self.free_targets: tuple[str, ...] = TARGETS

    def _landing(self, stone: int) -> str:
        cell = HOME_DROP_CELL if self.arm == HOME else self.arm
        if cell in CELL_NAMES:
            return STACKED if cell in self.stones else cell
        return OFF_BOARD

    def _cell(self, stone: int) -> str | None:
        """The board cell the stone lies in; a carried stone lowered into a cell by
        ``place_*`` counts, as in physics (it is at the cell's height)."""
        where = self.stones[stone]
        if where == CARRIED and self.arm in CELL_NAMES:
            return self.arm
        return where if where in CELL_NAMES else None

    def _stone_states(self) -> list[StoneState]:
        return [
            StoneState(
                cell=self._cell(stone),
                held=self.held == stone,
                at_supply=where == SUPPLY,
            )
            for stone, where in enumerate(self.stones)
        ]

    def _evaluate(self) -> Outcome:
        return tictactoe_outcome(
            self._stone_states(), self.free_targets, self._hand_open(), self.arm == HOME
        )

    def _encode(self) -> NDArray[np.float64]:
        held = None if self.held is None else STONES[self.held]
        return encode_symbolic(self.layout, held, [self._cell(s) for s in range(len(STONES))])
