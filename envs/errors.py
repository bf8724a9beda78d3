"""Project exception of the ``envs`` package."""

from mpgrammar.errors import MPGrammarError


class EnvError(MPGrammarError):
    """A user's mistake with a scene, task, demonstration or library file.

    The message names the file, task or primitive at fault.
    """
