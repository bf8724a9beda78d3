"""The exception a user sees when a study's input (a settings file, a budget, a run folder) is at
fault."""

from mpgrammar.errors import MPGrammarError


class StudyError(MPGrammarError):
    """Bad study input: the message names the file, key, task or argument at fault."""
