"""The toolbox assembly (paper Section V-B): hand four boards and four screws to a person.

The folder holds the task whole: ``toolbox.xml`` (the scene's MJCF, including the shared Panda
and table of ``envs/assets``), ``scene.py`` (the MuJoCo scene with its dispenser and person),
``demonstration.py`` (the scripted demonstration of each primitive), ``logic.py`` (primitives,
valid orders, outcome), ``env.py`` (``MPGrammar/ToolboxAssembly-v0``), ``observation.py`` (the
observation layout), ``twin.py`` (``MPGrammar/ToolboxAssemblySymbolic-v0``, the physics-free
twin) and ``data/`` (the shipped library, and the paper's demonstrations ``toolbox.demos`` and
best grammar ``toolbox_fig8.pcfg`` that ``PAPER`` names). ``MPGrammar/ToolboxAssembly-v1``
(randomised situations, the ballot rule, the scene fixes) adds ``toolbox_v1.xml``,
``scene_v1.py``, ``logic_v1.py``, ``env_v1.py``, ``recording_v1.py`` and
``data/library_v1.npz``; its twin, ``MPGrammar/ToolboxAssemblySymbolic-v1``, is in ``twin.py``.
This module is what the registry (``envs.registry``) reads: plain data, no MuJoCo.
"""

from pathlib import Path

from envs.registry import (
    ComparisonDemonstrations,
    PaperSettings,
    TaskSpec,
    read_recorded_demos,
)
from envs.toolbox.logic import DEMONSTRATED_ASSEMBLIES
from envs.toolbox.logic_v1 import ASSEMBLIES

PAPER = PaperSettings(
    demos_file="toolbox.demos",
    reference_file="toolbox_fig8.pcfg",
    eta_rules=9,
    eta_productions=2,
    eta_length=2,
    operator_weights={"merge": 1, "split": 1, "chunk": 2, "insert": 2},
    paper_accepted=303,
)
"""Section V-B's settings: chunk and insert proposed twice as often; 303 of 400 accepted."""

FOLDER = Path(__file__).parent

#: An assembly's episode limit in primitives (the envs' ``max_primitives``): v0's take 40.
MAX_EPISODE_STEPS = 60


def comparison_demonstrations_v1() -> ComparisonDemonstrations:
    """The toolbox v1 demonstrations the studies' agents learn from: the shipped pool
    ``data/compare_v1.demos`` (16 assemblies recorded in random v1 situations, with their
    physics steps; see its README)."""
    return read_recorded_demos(FOLDER / "data" / "compare_v1.demos")


TASKS = (
    TaskSpec(
        name="toolbox",
        env_id="MPGrammar/ToolboxAssembly-v0",
        env_entry_point="envs.toolbox.env:ToolboxAssemblyEnv",
        folder=FOLDER,
        max_episode_steps=MAX_EPISODE_STEPS,
        scene_entry_point="envs.toolbox.scene:ToolboxScene",
        demonstrations=DEMONSTRATED_ASSEMBLIES,
        n_demos=3,
        paper=PAPER,
        twin_entry_point="envs.toolbox.twin:ToolboxAssemblySymbolicEnv",
    ),
    TaskSpec(
        name="toolbox-v1",
        env_id="MPGrammar/ToolboxAssembly-v1",
        env_entry_point="envs.toolbox.env_v1:ToolboxAssemblyV1Env",
        folder=FOLDER,
        max_episode_steps=MAX_EPISODE_STEPS,
        scene_entry_point="envs.toolbox.scene_v1:ToolboxSceneV1",
        demonstrations=ASSEMBLIES,
        demonstration_chooser="envs.toolbox.logic_v1:choose_assembly",
        language_entry_point="envs.toolbox.logic_v1:valid_sequences",
        recorder="envs.toolbox.recording_v1:record_and_learn",
        induction_settings="toolbox",
        n_demos=16,
        library_file="library_v1.npz",
        twin_entry_point="envs.toolbox.twin:ToolboxAssemblyV1SymbolicEnv",
        comparison_demonstrations="envs.toolbox:comparison_demonstrations_v1",
    ),
)
