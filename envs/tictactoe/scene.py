"""The tic-tac-toe scene: two stones at the ``near`` and ``far`` supply positions, a 3x3 board
whose cells ``left`` and ``right`` are the targets of a turn."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from envs.scenes import Scene

STONES = ("stone_near", "stone_far")
SUPPLY = ("near", "far")
TARGET_CELLS = ("left", "right")
#: Half the width of a board cell: a stone whose centre is this close to a cell centre is in it.
CELL_HALF_WIDTH_M = 0.045
STONE_HALF_HEIGHT_M = 0.02
BOARD_TOP_M = 0.008


class TicTacToeScene(Scene):
    """The tic-tac-toe scene. ``reset`` jitters both stones uniformly by ``object_jitter_m``."""

    task = "tictactoe"
    mjcf = Path(__file__).parent / "tictactoe.xml"
    demonstration = "envs.tictactoe.demonstration:scripted_motions"
    objects = STONES

    def _reset_objects(self) -> None:
        for stone, supply in zip(STONES, SUPPLY, strict=True):
            xy = self.site_position(supply)[:2] + self.rng.uniform(
                -self.object_jitter_m, self.object_jitter_m, 2
            )
            yaw = self.rng.uniform(-np.pi, np.pi)
            self.place_free_body(stone, np.array([*xy, STONE_HALF_HEIGHT_M]), yaw)

    def site_position(self, site: str) -> NDArray[np.float64]:
        """(3,) world position of a named site (``near``, ``far``, ``left``, ``right``)."""
        return self.data.site_xpos[self.model.site(site).id].copy()

    def stone_cell(self, stone: str) -> str | None:
        """The target cell (``left`` / ``right``) in which ``stone`` rests on the board, if any."""
        position = self.body_position(stone)
        if abs(position[2] - (BOARD_TOP_M + STONE_HALF_HEIGHT_M)) > 0.01:
            return None
        for cell in TARGET_CELLS:
            offset = position[:2] - self.site_position(cell)[:2]
            if np.max(np.abs(offset)) < CELL_HALF_WIDTH_M:
                return cell
        return None

    def stones_in_cell(self, cell: str) -> list[str]:
        """The stones resting in ``cell``."""
        return [stone for stone in STONES if self.stone_cell(stone) == cell]

    def is_success(self) -> bool:
        """A stone rests in a target cell and no stone is held."""
        placed = [s for s in STONES if self.stone_cell(s) is not None]
        return bool(placed) and not any(self.is_grasped(s) for s in STONES)

    def half_height(self, kind: str) -> float:
        """Half the height of an object of ``kind`` (only "stone" here)."""
        return STONE_HALF_HEIGHT_M
