"""The tic-tac-toe scenes. v0: two stones at the ``near`` and ``far`` supply positions, a 3x3
board whose cells ``left`` and ``right`` are the targets of a turn. v1
(:class:`TicTacToeV1Scene`): the nine cells, sources that may be empty, cells taken at reset."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from envs.scenes import Scene
from envs.supply import Supply
from envs.tictactoe.logic import CELLS as V1_CELLS
from envs.tictactoe.logic import draw_situation_v1
from envs.tictactoe.observation import BOARD_STONES, ROBOT_STONES

STONES = ("stone_near", "stone_far")
SUPPLY = ("near", "far")
TARGET_CELLS = ("left", "right")
#: Half the width of a board cell: a stone whose centre is this close to a cell centre is in it.
CELL_HALF_WIDTH_M = 0.045
STONE_HALF_HEIGHT_M = 0.02
BOARD_TOP_M = 0.008


def _stone(name: str) -> Supply:
    site = name.removeprefix("stone_")
    return Supply(name, f"pick_{site}", lambda scene: scene.site_position(site)[:2], lambda _: name)


class TicTacToeScene(Scene):
    """The tic-tac-toe scene. ``reset`` jitters both stones uniformly by ``object_jitter_m``."""

    task = "tictactoe"
    mjcf = Path(__file__).parent / "tictactoe.xml"
    demonstration = "envs.tictactoe.demonstration:scripted_motions"
    objects = STONES
    supplies = (_stone("stone_near"), _stone("stone_far"))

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

    def replay_succeeded(self, sequence: tuple[str, ...]) -> bool:
        """The picked stone, and only it, rests in the cell placed on, released."""
        stone = "stone_" + sequence[0].removeprefix("pick_")
        cell = sequence[2].removeprefix("place_")
        return bool(self.stones_in_cell(cell) == [stone] and not self.is_grasped(stone))


# --- MPGrammar/TicTacToeTurn-v1 ----------------------------------------------------------------

#: Half-width (each axis) of the uniform jitter of a stone about its source.
SOURCE_JITTER_M = 0.05
#: A stone lying on the table within this (each axis) of a source's nominal place is at it.
SOURCE_HALF_WIDTH_M = 0.065
#: Half-width (each axis) of the jitter of a board stone about its cell's centre.
BOARD_STONE_JITTER_M = 0.01
#: Where stones not in play wait: a row on the table out of the arm's way.
SPARE_XY = tuple((0.30 + 0.08 * i, 0.6) for i in range(8))
#: A stone within this height (m) of lying flat lies flat.
FLAT_TOLERANCE_M = 0.01


def _source(source: str) -> Supply:
    def body(scene: TicTacToeV1Scene) -> str:
        return scene.stone_at_source(source) or f"stone_{source}"

    return Supply(f"stone_{source}", f"pick_{source}", lambda s: s.site_position(source)[:2], body)


class TicTacToeV1Scene(TicTacToeScene):
    """The v1 scene: the full board, sources that may be empty, cells taken by earlier stones.

    ``reset`` draws the situation from the scene's generator with
    ``envs.tictactoe.logic.draw_situation_v1`` (which the twin uses too): which sources hold a
    stone (each of the three non-empty subsets of ``near``/``far`` with probability 1/3), how
    many cells are taken (0-6, uniformly) and which (uniformly). Then the poses: each stocked
    stone uniformly within +-``object_jitter_m`` (default 5 cm) of its source on each axis with
    a random yaw, each taken cell's blue stone lying flat within +-1 cm of the cell's centre.
    Stones not in play wait at rest in a spare row (y = 0.6 m). ``stocked_at_reset`` and
    ``taken_at_reset`` record the draw; every check of the task reads the stones' poses, not
    these.
    """

    task = "tictactoe-v1"
    mjcf = Path(__file__).parent / "tictactoe_v1.xml"
    demonstration = "envs.tictactoe.demonstration:scripted_motions_v1"
    objects: tuple[str, ...] = ROBOT_STONES + BOARD_STONES  # type: ignore[assignment]
    supplies = (_source("near"), _source("far"))

    def __init__(self, object_jitter_m: float = SOURCE_JITTER_M) -> None:
        super().__init__(object_jitter_m)
        self.stocked_at_reset: tuple[str, ...] = SUPPLY
        self.taken_at_reset: tuple[str, ...] = ()
        board = self.model.body("board").id
        self._board_xy = self.model.body_pos[board][:2].copy()
        self._stone_qpos = {
            stone: int(self.model.jnt_qposadr[self.model.body(stone).jntadr[0]])
            for stone in self.objects
        }

    def body_position(self, body: str) -> NDArray[np.float64]:
        """(3,) world position of a body; a stone's from its joint's ``qpos``, which is current
        after ``mj_step`` (``xpos`` is one physics step behind it then, so a pickled copy of the
        env, whose ``xpos`` is recomputed, would see the stones 1e-6 m elsewhere)."""
        adr = self._stone_qpos.get(body)
        if adr is None:
            return super().body_position(body)
        return self.data.qpos[adr : adr + 3].copy()

    def _reset_objects(self) -> None:
        rng = self.rng
        situation = draw_situation_v1(rng)  # first, as the twin draws it
        self.stocked_at_reset, self.taken_at_reset = situation.stocked, situation.taken
        n_taken = len(self.taken_at_reset)
        spare = iter(SPARE_XY)
        for stone, source in zip(ROBOT_STONES, SUPPLY, strict=True):
            if source in self.stocked_at_reset:
                jitter = rng.uniform(-self.object_jitter_m, self.object_jitter_m, 2)
                xy = self.site_position(source)[:2] + jitter
                yaw = rng.uniform(-np.pi, np.pi)
                self.place_free_body(stone, np.array([*xy, STONE_HALF_HEIGHT_M]), yaw)
            else:
                self.place_free_body(stone, np.array([*next(spare), STONE_HALF_HEIGHT_M]))
        for i, stone in enumerate(BOARD_STONES):
            if i < n_taken:
                jitter = rng.uniform(-BOARD_STONE_JITTER_M, BOARD_STONE_JITTER_M, 2)
                xy = self.site_position(self.taken_at_reset[i])[:2] + jitter
                z = BOARD_TOP_M + STONE_HALF_HEIGHT_M
                self.place_free_body(stone, np.array([*xy, z]), rng.uniform(-np.pi, np.pi))
            else:
                self.place_free_body(stone, np.array([*next(spare), STONE_HALF_HEIGHT_M]))

    def stone_at_source(self, source: str) -> str | None:
        """The stone lying flat on the table at ``source`` (``near``/``far``), if any."""
        centre = self.site_position(source)[:2]
        for stone in self.objects:
            position = self.body_position(stone)
            if abs(position[2] - STONE_HALF_HEIGHT_M) > FLAT_TOLERANCE_M:
                continue
            if np.max(np.abs(position[:2] - centre)) < SOURCE_HALF_WIDTH_M:
                return stone
        return None

    def board_cell(self, xy: NDArray[np.float64]) -> str | None:
        """The board cell above which the point ``xy`` (world, m) lies, or None."""
        offset = xy - self._board_xy
        if np.max(np.abs(offset)) >= 3 * CELL_HALF_WIDTH_M:
            return None
        row, col = ((offset + 3 * CELL_HALF_WIDTH_M) // (2 * CELL_HALF_WIDTH_M)).astype(int)
        return V1_CELLS[3 * min(int(row), 2) + min(int(col), 2)]

    def stone_cell(self, stone: str) -> str | None:
        """The cell in which ``stone`` lies flat on the board, or None."""
        position = self.body_position(stone)
        if abs(position[2] - (BOARD_TOP_M + STONE_HALF_HEIGHT_M)) > FLAT_TOLERANCE_M:
            return None
        return self.board_cell(position[:2])

    def stones_in_cell(self, cell: str) -> list[str]:
        """The stones that lie flat in ``cell``."""
        return [stone for stone in self.objects if self.stone_cell(stone) == cell]

    def cell_taken(self, cell: str, held: str | None = None) -> bool:
        """A stone other than ``held`` is on the board above ``cell`` (flat, tipped or stacked)."""
        for stone in self.objects:
            position = self.body_position(stone)
            if stone != held and position[2] < 0.1 and self.board_cell(position[:2]) == cell:
                return True
        return False

    def _board_in_place(self) -> bool:
        placed = BOARD_STONES[: len(self.taken_at_reset)]
        return all(
            self.stone_cell(stone) == cell
            for stone, cell in zip(placed, self.taken_at_reset, strict=True)
        )

    def is_success(self) -> bool:
        """A robot stone lies in a cell free at reset, none is grasped, the board stones are in
        their cells."""
        free = set(V1_CELLS) - set(self.taken_at_reset)
        placed = any(self.stone_cell(stone) in free for stone in ROBOT_STONES)
        grasped = any(self.is_grasped(stone) for stone in self.objects)
        return placed and not grasped and self._board_in_place()

    def replay_succeeded(self, sequence: tuple[str, ...]) -> bool:
        """The picked stone, and only it, lies in the cell placed on, released; the board
        stones are in their cells."""
        stone = "stone_" + sequence[0].removeprefix("pick_")
        cell = sequence[2].removeprefix("place_")
        return bool(
            cell not in self.taken_at_reset
            and self.stones_in_cell(cell) == [stone]
            and not self.is_grasped(stone)
            and self._board_in_place()
        )
