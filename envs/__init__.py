"""MuJoCo scenes, the scripted demonstrator and the primitive-level Gymnasium tasks.

Shared mechanics live here (``base``, ``scenes``, ``executor``, ``ik``, ``demonstrator``,
``recording``, ``rendering``, ``video``, ``vector``, ``logic``); each task is one folder
(``tictactoe/``, ``toolbox/``) listed in ``envs.registry``. ``import envs`` registers every
task's env (namespace ``MPGrammar``). Entry points are strings, so importing this package loads
neither MuJoCo nor a primitive library; ``gym.make`` does, and
``gym.make("envs:MPGrammar/TicTacToeTurn-v0")`` imports this package itself.
"""

from envs.registry import register_envs

register_envs()
