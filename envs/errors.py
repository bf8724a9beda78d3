"""Project exception of the ``envs`` package."""


class EnvError(ValueError):
    """A user's mistake with a scene, task, demonstration or library file.

    The message names the file, task or primitive at fault.
    """
