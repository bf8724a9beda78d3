"""The exception a user sees when an agent's input (grammar, model file, env) is at fault."""


class AgentError(ValueError):
    """Bad agent input: the message names the file, primitive or option at fault."""
