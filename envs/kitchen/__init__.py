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

from envs.registry import ComparisonBudget, TaskSpec

#: The agents compared on the kitchen at the ci budget: the PCFG agent, the memorising baselines
#: and MaskablePPO (a few hundred training steps only: the kitchen runs ~280 of its own steps/s,
#: ~30 per primitive); the full budget compares every agent.
CI_AGENTS = ("pcfg", "replay", "ngram", "maskable-ppo")

TASKS = (
    TaskSpec(
        name="kitchen",
        env_id="MPGrammar/KitchenPrimitives-v0",
        env_entry_point="envs.kitchen.env:KitchenPrimitivesEnv",
        folder=Path(__file__).parent,
        language_entry_point="envs.kitchen.logic:valid_sequences",
        recorder="envs.kitchen.recording:record_task",
        n_demos=40,
        twin_entry_point="envs.kitchen.twin:KitchenPrimitivesSymbolicEnv",
        comparison_demonstrations="envs.kitchen.recording:comparison_demonstrations",
        induction_settings="toolbox",
        comparison={
            "ci": ComparisonBudget(
                ppo_steps=256,
                eval_every=128,
                agents=CI_AGENTS,
                final_episodes=10,
                checked_episodes=40,
                curve_episodes=3,
                pcfg_bar=0.5,
            ),
            "full": ComparisonBudget(ppo_steps=10_240, eval_every=2048, checked_episodes=100),
        },
    ),
)
