"""The tic-tac-toe turn (paper Section V-A): a stone from a supply into a free target cell.

The folder holds the task whole: ``tictactoe.xml`` (the scene's MJCF, including the shared
Panda and table of ``envs/assets``), ``scene.py`` (the MuJoCo scene), ``demonstration.py``
(the scripted demonstration of each primitive), ``logic.py`` (primitives, demonstrated turns,
outcome), ``env.py`` (``MPGrammar/TicTacToeTurn-v0``), ``observation.py`` (the observation layout),
``twin.py`` (``MPGrammar/TicTacToeTurnSymbolic-v0``, the physics-free twin), ``tictactoe_v1.xml``
and ``env_v1.py`` (``MPGrammar/TicTacToeTurn-v1``: the full board, randomised situations,
contextual picks), ``twin_v1.py`` (``MPGrammar/TicTacToeTurnSymbolic-v1``, its twin) and
``data/`` (the shipped libraries, and the paper's demonstrations
``tictactoe.demos`` and best grammar ``tictactoe_fig4b.pcfg`` that ``PAPER`` names). This module
is what the registry (``envs.registry``) reads: plain data, no MuJoCo import.
"""

from pathlib import Path

from envs.registry import (
    ComparisonDemonstrations,
    PaperSettings,
    TaskSpec,
    read_recorded_demos,
)
from envs.tictactoe.logic import DEMONSTRATED_TURNS

FOLDER = Path(__file__).parent

PAPER = PaperSettings(
    demos_file="tictactoe.demos",
    reference_file="tictactoe_fig4b.pcfg",
    eta_rules=5,
    eta_productions=2,
    eta_length=3,
    operator_weights={"merge": 1, "split": 1, "chunk": 1, "insert": 1},
    paper_accepted=324,
)
"""Section V-A's settings: every eta_op 1; the paper's chain accepted 324 of 400."""

#: A turn's episode limit in primitives (the envs' ``max_primitives``): a turn takes 5.
MAX_EPISODE_STEPS = 10


def comparison_demonstrations_v1() -> ComparisonDemonstrations:
    """The tic-tac-toe v1 demonstrations the studies' agents learn from: the shipped pool
    ``data/compare_v1.demos`` (16 turns recorded in random v1 situations, with their physics
    steps; see its README)."""
    return read_recorded_demos(FOLDER / "data" / "compare_v1.demos")


TASKS = (
    TaskSpec(
        name="tictactoe",
        env_id="MPGrammar/TicTacToeTurn-v0",
        env_entry_point="envs.tictactoe.env:TicTacToeTurnEnv",
        folder=FOLDER,
        max_episode_steps=MAX_EPISODE_STEPS,
        scene_entry_point="envs.tictactoe.scene:TicTacToeScene",
        demonstrations=DEMONSTRATED_TURNS,
        n_demos=16,
        paper=PAPER,
        twin_entry_point="envs.tictactoe.twin:TicTacToeTurnSymbolicEnv",
    ),
    TaskSpec(
        name="tictactoe-v1",
        env_id="MPGrammar/TicTacToeTurn-v1",
        env_entry_point="envs.tictactoe.env_v1:TicTacToeTurnV1Env",
        folder=FOLDER,
        max_episode_steps=MAX_EPISODE_STEPS,
        scene_entry_point="envs.tictactoe.scene:TicTacToeV1Scene",
        demonstration_chooser="envs.tictactoe.demonstration:choose_turn_v1",
        language_entry_point="envs.tictactoe.logic:valid_turns_v1",
        recorder="envs.contexts:record_and_learn_contextual",
        induction_settings="tictactoe",
        n_demos=16,
        library_file="library_v1.npz",
        twin_entry_point="envs.tictactoe.twin_v1:TicTacToeTurnV1SymbolicEnv",
        comparison_demonstrations="envs.tictactoe:comparison_demonstrations_v1",
    ),
)
