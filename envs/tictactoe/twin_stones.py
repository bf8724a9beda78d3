"""The stone mechanics both tic-tac-toe twins share (``twin`` for v0, ``twin_v1`` for v1).

An arm that goes to a stone's supply (``pick_*``), above a cell (``place_*``) or home, carrying
what it holds; a gripper that grasps the stone lying at the supply the arm is at (``close``) and
releases the held stone (``open``) back at its supply, when the arm has not moved, or where the
version's :meth:`StoneTwin._landing` puts it. Each twin states only what differs: which stone a
``pick_*`` goes to and what a second pick does, where a released stone lands, which cells count
as taken, and the facts its version's observation encodes.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from envs.logic import HandState, feasible_mask
from envs.symbolic import SymbolicEnv, commanded_opening_m

#: Where a stone can be in both versions: at its supply, carried by the gripper, or on the
#: table outside the board (each version adds its board places).
SUPPLY, CARRIED, OFF_BOARD = "supply", "carried", "off_board"
HOME = "home"


class StoneTwin(SymbolicEnv):
    """Base of the tic-tac-toe twins (see the subclasses for the full docs).

    The symbolic state: ``arm`` (``HOME``, ``f"{SUPPLY}_{stone}"`` or the cell of the last
    ``place_*``), ``gripper_closed``, ``held`` (the held stone's index or None) and ``stones``
    (where each stone lies). Hooks: ``_initial_stones``, ``_landing`` and optionally
    ``_pick``, ``_targets``; ``_encode`` gives the version's encoding of the state (the base
    adds the commanded gripper opening).
    """

    #: The stone (index into ``stones``) each ``pick_*`` primitive goes to.
    picks: ClassVar[dict[str, int]] = {}

    def _initial_stones(self) -> list[str]:
        """Where each stone lies at reset."""
        raise NotImplementedError

    def _landing(self, stone: int) -> str:
        """Where the held stone comes to rest when the gripper opens away from its supply."""
        raise NotImplementedError

    def _pick(self, stone: int) -> None:
        """``pick_*`` of ``stone``: the arm goes to its supply."""
        self.arm = f"{SUPPLY}_{stone}"

    def _targets(self) -> dict[str, bool] | None:
        """For each ``place_*``, whether its cell can take a stone (None: all can)."""
        return None

    def _reset_task(self, options: dict[str, Any] | None) -> None:
        self.arm = HOME
        self.gripper_closed = False
        self.held: int | None = None
        self.stones = self._initial_stones()

    def _apply(self, name: str) -> None:
        if name in self.picks:
            self._pick(self.picks[name])
        elif name.startswith("place_") or name == HOME:
            self.arm = name.removeprefix("place_")
            if self.held is not None:
                self.stones[self.held] = CARRIED
        elif name == "close":
            self.gripper_closed = True
            for stone, where in enumerate(self.stones):
                if self.arm == f"{SUPPLY}_{stone}" and where == SUPPLY:
                    self.held = stone
        elif name == "open":
            self.gripper_closed = False
            if self.held is not None:
                at_supply = self.stones[self.held] == SUPPLY  # the arm has not moved
                self.stones[self.held] = SUPPLY if at_supply else self._landing(self.held)
                self.held = None

    def _hand_open(self) -> bool:
        """The gripper is open and holds nothing."""
        return not self.gripper_closed and self.held is None

    def _feasible(self) -> NDArray[np.bool_]:
        hand = HandState(self.gripper_closed, self.held is not None)
        supply = {pick: self.stones[stone] == SUPPLY for pick, stone in self.picks.items()}
        return feasible_mask(self.primitive_names, hand, supply, self._targets())

    def _encode(self) -> NDArray[np.float64]:
        """The stones' entries of the observation: the version's ``encode_symbolic`` of
        ``envs.tictactoe.observation`` applied to this state."""
        raise NotImplementedError

    def _symbolic_obs(self) -> NDArray[np.float64]:
        obs = self._encode()
        obs[self.layout["gripper_command"]] = commanded_opening_m(self.gripper_closed)
        return obs
