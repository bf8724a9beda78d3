"""The toolbox assembly (paper Section V-B): hand four boards and four screws to a person.

The folder holds the task whole: ``toolbox.xml`` (the scene's MJCF, including the shared Panda
and table of ``envs/assets``), ``scene.py`` (the MuJoCo scene with its dispenser and person),
``demonstration.py`` (the scripted demonstration of each primitive), ``logic.py`` (primitives,
valid orders, outcome), ``env.py`` (``MPGrammar/ToolboxAssembly-v0``), ``observation.py`` (the
observation layout), ``twin.py`` (``MPGrammar/ToolboxAssemblySymbolic-v0``, the physics-free
twin) and ``data/`` (the shipped library). This module is what the registry
(``envs.registry``) reads: plain data, no MuJoCo.
"""

from pathlib import Path

from envs.registry import ComparisonBudget, TaskSpec
from envs.toolbox.logic import DEMONSTRATED_ASSEMBLIES

TASKS = (
    TaskSpec(
        name="toolbox",
        env_id="MPGrammar/ToolboxAssembly-v0",
        env_entry_point="envs.toolbox.env:ToolboxAssemblyEnv",
        folder=Path(__file__).parent,
        scene_entry_point="envs.toolbox.scene:ToolboxScene",
        demonstrations=DEMONSTRATED_ASSEMBLIES,
        n_demos=3,
        twin_entry_point="envs.toolbox.twin:ToolboxAssemblySymbolicEnv",
        comparison={
            "ci": ComparisonBudget(ppo_steps=2048, eval_every=1024),
            "full": ComparisonBudget(ppo_steps=20_480, eval_every=2048),
        },
    ),
)
