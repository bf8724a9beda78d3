"""The exception a user sees when an agent's input (grammar, model file, env) is at fault."""

from mpgrammar.errors import MPGrammarError


class AgentError(MPGrammarError):
    """Bad agent input: the message names the file, primitive or argument at fault."""
