"""``MPGrammar/TicTacToeTurnSymbolic-v1``: the full-board turn without physics (``envs.symbolic``).

The state is what ``envs.tictactoe.env_v1`` reads from the simulation: the situation drawn at
reset (``envs.tictactoe.logic.draw_situation_v1``, the physics scene's own draw), where the arm
is, whether the gripper is closed, which red stone it holds and where each red stone lies. Masks
come from ``envs.logic.feasible_mask`` with the supply and targets the physics env computes, and
outcomes from ``envs.tictactoe.logic.tictactoe_v1_outcome``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.errors import EnvError
from envs.layout import ObservationLayout
from envs.logic import Outcome
from envs.tictactoe.logic import (
    CELLS,
    MAX_TAKEN_CELLS,
    PRIMITIVES_V1,
    SOURCES,
    SituationV1,
    StoneState,
    draw_situation_v1,
    tictactoe_v1_outcome,
)
from envs.tictactoe.observation import (
    ROBOT_STONES,
    SYMBOLIC_FIELDS_V1,
    encode_symbolic_v1,
    observation_layout_v1,
)
from envs.tictactoe.twin_stones import CARRIED, HOME, OFF_BOARD, SUPPLY, StoneTwin

#: Where a red stone can be, besides at its source, carried or elsewhere on the table
#: (``twin_stones``): in the spare row (its source was not stocked), flat in a board cell (the
#: cell's name), or on top of a stone in a cell (``STACKED + cell``).
SPARE, STACKED = "spare", "stacked_"


class TicTacToeTurnV1SymbolicEnv(StoneTwin):
    """The full-board tic-tac-toe turn's twin: the physics env's actions, masks, rewards and
    observation space, without MuJoCo.

    ## Description
    ``MPGrammar/TicTacToeTurn-v1`` (``envs.tictactoe.env_v1.TicTacToeTurnV1Env``) with each
    primitive executed symbolically, as the v0 twin executes v0: ``pick_S`` puts the arm at
    source S, ``close`` grasps the stone lying at the source the arm is at, ``place_C`` carries
    the held stone down onto cell C (a stone lowered there counts as lying in C while held, as
    in physics), ``home`` goes home carrying what is held, ``open`` releases the held stone
    where the arm is: in cell C, or back at its source (the arm has not moved); released at
    home it falls outside the cells (``stone_outside_board``, see below). A ``pick_S`` with
    the arm already at source S pushes the stone off its source (it then lies outside the
    board: ``stone_outside_board``). The blue stones and the spare stones never move in the
    twin (the mask keeps a held stone off taken cells).

    These rules were set from physics measured with the shipped library (the README's "PPO in
    the physics-free twins" gives the counts). Released at home (``pick close home open
    home``) the stone drops onto the board below the home pose, near cell 1, and makes a valid
    turn in about a third of the resets only: elsewhere it is still sliding, comes to rest
    outside the cells, or disturbs a blue stone. A deterministic twin cannot be right about
    such a drop; it denies it, as the toolbox v1 twin denies the takes physics completes in
    less than 90% of resets: a policy that drops at home succeeds in about a third of physics
    episodes, so denying the drop should not raise the twin's decisions to 90% above physics'.
    (A twin in which the drop always landed in cell 1 taught PPO the 4-primitive turn ``pick
    close home open``, which then failed in most physics episodes.) ``pick close open close
    open pick`` of one source pushes the stone aside (``stone_outside_board``); physics'
    ``stocked_sources`` entry is then 0 or 1 depending on where the stone ends (the twin: 0).
    ``pick close place_C place_D open home`` agrees with the twin at every step. Not
    modelled: a ``close`` over a released stone in a cell (physics may grasp it
    again), a stone knocked by the arm.

    ## Action Space
    ``Discrete(14)``, the physics env's primitives in its order (``primitive_names``).

    ## Observation Space
    The physics env's ``Box((100,), float64)`` (``envs.tictactoe.observation``). Filled:
    ``gripper_command`` (0.08 m open, 0 closed), ``held``, ``stocked_sources``,
    ``occupied_cells``, ``previous_primitive`` and ``progress``; the joint and pose entries
    are 0.

    ## Rewards
    The physics env's (``tictactoe_v1_outcome``): +1 (term ``"turn"``) for a valid turn: a red
    stone from a source lies in a cell free at reset, the hand is open and at home.

    ## Starting State
    Arm at home, gripper open. The situation is drawn from the ``reset`` seed with the physics
    scene's function (``draw_situation_v1``): the same seed gives the twin and the physics env
    the same stocked sources and taken cells. ``reset(options={"stocked": ("near",), "taken":
    ("cell0", "cell4")})`` sets a situation instead (non-empty ``stocked`` among ``near``/
    ``far``, at most 6 ``taken`` cells).

    ## Episode End
    As in physics: terminated on a valid turn (success) or a red stone at rest outside the
    cells or on another stone after leaving its source (``"stone_outside_board"``); truncated
    after ``max_primitives`` (default 10).

    ## Arguments
    ``gym.make("MPGrammar/TicTacToeTurnSymbolic-v1", max_primitives=10)``. ``info`` of
    ``reset`` also holds ``stocked`` and ``taken``.
    """

    task = "tictactoe-v1"
    primitive_order = PRIMITIVES_V1
    default_max_primitives = 10
    symbolic_fields = SYMBOLIC_FIELDS_V1
    picks = {f"pick_{source}": stone for stone, source in enumerate(SOURCES)}  # noqa: RUF012

    def _observation_layout(self) -> ObservationLayout:
        return observation_layout_v1()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        obs, info = super().reset(seed=seed, options=options)
        info.update(stocked=self.situation.stocked, taken=self.situation.taken)
        return obs, info

    def _reset_task(self, options: dict[str, Any] | None) -> None:
        self.situation = _situation(options) if options else draw_situation_v1(self.np_random)
        super()._reset_task(options)

    def _initial_stones(self) -> list[str]:
        return [SUPPLY if s in self.situation.stocked else SPARE for s in SOURCES]

    def _pick(self, stone: int) -> None:
        if self.arm == f"{SUPPLY}_{stone}":  # picked again from its pose: pushed aside
            self.stones[stone] = OFF_BOARD
        super()._pick(stone)

    def _landing(self, stone: int) -> str:
        cell = self.arm
        if cell not in CELLS:  # at home: dropped off the cells (the class docstring)
            return OFF_BOARD
        return f"{STACKED}{cell}" if self._taken(cell, stone) else cell

    def _taken(self, cell: str, stone: int | None) -> bool:
        """A stone other than red stone ``stone`` is on the board above ``cell`` (the physics
        scene's ``cell_taken``)."""
        if cell in self.situation.taken:
            return True
        return any(
            other != stone and self._board_cell(other) == cell for other in range(len(SOURCES))
        )

    def _board_cell(self, stone: int) -> str | None:
        """The cell above which red stone ``stone`` is on the board (flat, stacked or held
        down onto it)."""
        where = self.stones[stone]
        if where == CARRIED and self.arm in CELLS:
            return self.arm
        if where.startswith(STACKED):
            return where.removeprefix(STACKED)
        return where if where in CELLS else None

    def _cell(self, stone: int) -> str | None:
        """The cell red stone ``stone`` lies flat in (a stone held down onto a cell counts)."""
        cell = self._board_cell(stone)
        return None if cell is None or self.stones[stone].startswith(STACKED) else cell

    def _evaluate(self) -> Outcome:
        robot = [
            StoneState(cell=self._cell(i), held=self.held == i, at_supply=where == SUPPLY)
            for i, where in enumerate(self.stones)
            if SOURCES[i] in self.situation.stocked
        ]
        others = [StoneState(cell=cell, at_supply=True) for cell in self.situation.taken]
        free = tuple(c for c in CELLS if c not in self.situation.taken)
        return tictactoe_v1_outcome(robot, others, free, self._hand_open(), self.arm == HOME)

    def _targets(self) -> dict[str, bool]:
        return {f"place_{c}": not self._taken(c, self.held) for c in CELLS}

    def _encode(self) -> NDArray[np.float64]:
        held = None if self.held is None else ROBOT_STONES[self.held]
        stocked = [SOURCES[i] for i, where in enumerate(self.stones) if where == SUPPLY]
        cells = [*self.situation.taken, *(self._cell(i) for i in range(len(self.stones)))]
        return encode_symbolic_v1(self.layout, held, stocked, cells)


def _situation(options: dict[str, Any]) -> SituationV1:
    """The situation ``reset(options=...)`` sets (``stocked`` and ``taken``), checked."""
    unknown = set(options) - {"stocked", "taken"}
    stocked = tuple(s for s in SOURCES if s in options.get("stocked", ()))
    taken = tuple(c for c in CELLS if c in options.get("taken", ()))
    if (
        unknown
        or not stocked
        or len(stocked) != len(options.get("stocked", ()))
        or len(taken) != len(options.get("taken", ()))
        or len(taken) > MAX_TAKEN_CELLS
    ):
        raise EnvError(
            f"TicTacToeTurnSymbolic-v1.reset: options {options!r} are not a v1 situation "
            f"(keys 'stocked': non-empty, distinct among {SOURCES}; 'taken': at most "
            f"{MAX_TAKEN_CELLS} distinct of {CELLS})"
        )
    return SituationV1(stocked, taken)
