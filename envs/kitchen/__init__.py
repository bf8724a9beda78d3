"""The kitchen task: gymnasium-robotics' ``FrankaKitchen-v1`` sequenced by movement primitives.

- ``scene.py``: the wrapped kitchen and the tracking controller that drives its joint-velocity
  actions;
- ``logic.py``: subtasks, primitive names, feasibility, outcomes, the valid sequences;
- ``demonstration.py``: the scripted IK demonstrator of every primitive;
- ``recording.py``: recorded demonstrations and the learned library (``mpgrammar demos kitchen``);
- ``observation.py``: the observation layout, shared by the env and its twin;
- ``env.py``: ``MPGrammar/KitchenPrimitives-v0``;
- ``twin.py``: ``MPGrammar/KitchenPrimitivesSymbolic-v0``, the physics-free twin;
- ``data/``: the shipped primitive library.

Importing this package loads nothing heavy; ``gym.make`` of the env loads MuJoCo and the kitchen.
"""

from pathlib import Path

from envs.registry import TaskSpec

#: The episode limit in primitives of the default 4 subtasks (the envs' ``max_primitives``:
#: ``envs.kitchen.logic.PRIMITIVES_PER_SUBTASK_BUDGET`` = 6 per asked subtask).
MAX_EPISODE_STEPS = 24

TASKS = (
    TaskSpec(
        name="kitchen",
        env_id="MPGrammar/KitchenPrimitives-v0",
        env_entry_point="envs.kitchen.env:KitchenPrimitivesEnv",
        folder=Path(__file__).parent,
        max_episode_steps=MAX_EPISODE_STEPS,
        language_entry_point="envs.kitchen.logic:valid_sequences",
        recorder="envs.kitchen.recording:record_task",
        n_demos=40,
        twin_entry_point="envs.kitchen.twin:KitchenPrimitivesSymbolicEnv",
        comparison_demonstrations="envs.kitchen.recording:comparison_demonstrations",
        induction_settings="toolbox",
    ),
)
