"""The tic-tac-toe turn (paper Section V-A): a stone from a supply into a free target cell.

The folder holds the task whole: ``tictactoe.xml`` (the scene's MJCF, including the shared
Panda and table of ``envs/assets``), ``scene.py`` (the MuJoCo scene), ``demonstration.py``
(the scripted demonstration of each primitive), ``logic.py`` (primitives, demonstrated turns,
outcome), ``env.py`` (``MPGrammar/TicTacToeTurn-v0``), ``observation.py`` (the observation layout),
``twin.py`` (``MPGrammar/TicTacToeTurnSymbolic-v0``, the physics-free twin) and ``data/``
(the shipped library).
This module is what the registry (``envs.registry``) reads: plain data, no MuJoCo import.
"""

from pathlib import Path

from envs.registry import ComparisonBudget, TaskSpec
from envs.tictactoe.logic import DEMONSTRATED_TURNS

TASKS = (
    TaskSpec(
        name="tictactoe",
        env_id="MPGrammar/TicTacToeTurn-v0",
        env_entry_point="envs.tictactoe.env:TicTacToeTurnEnv",
        folder=Path(__file__).parent,
        scene_entry_point="envs.tictactoe.scene:TicTacToeScene",
        demonstrations=DEMONSTRATED_TURNS,
        n_demos=16,
        twin_entry_point="envs.tictactoe.twin:TicTacToeTurnSymbolicEnv",
        comparison={
            "ci": ComparisonBudget(ppo_steps=3072, eval_every=512),
            "full": ComparisonBudget(ppo_steps=10_240, eval_every=512),
        },
    ),
)
