"""MuJoCo scenes, the scripted demonstrator and the primitive-level Gymnasium tasks.

``import envs`` registers the tasks below (namespace ``MPGrammar``). Entry points are strings,
so importing this package loads neither MuJoCo nor a primitive library; ``gym.make`` does, and
``gym.make("envs:MPGrammar/TicTacToeTurn-v0")`` imports this package itself.
"""

from gymnasium.envs.registration import register

# Truncation (10 / 60 primitives) is the envs' own (``max_primitives``), not a TimeLimit wrapper.

register(
    id="MPGrammar/TicTacToeTurn-v0",
    entry_point="envs.tictactoe_turn:TicTacToeTurnEnv",
    max_episode_steps=None,
)
register(
    id="MPGrammar/ToolboxAssembly-v0",
    entry_point="envs.toolbox_assembly:ToolboxAssemblyEnv",
    max_episode_steps=None,
)
register(
    id="MPGrammar/KitchenPrimitives-v0",
    entry_point="envs.kitchen.env:KitchenPrimitivesEnv",
    max_episode_steps=None,
)
