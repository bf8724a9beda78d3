"""The one base of every exception that means "the user's input is at fault".

Each package raises its own subclass (``grammar.errors.GrammarError``,
``primitives.errors.PrimitiveError``, ``envs.errors.EnvError``, ``agents.errors.AgentError``),
whose message names the file, line, symbol, primitive or argument at fault in the library's own
words. The command line catches :class:`MPGrammarError` in one place and prints one line with
exit status 2. Standard library only, so that the pure packages (``grammar``, ``primitives``)
may import it.
"""


class MPGrammarError(ValueError):
    """Bad user input (a file, a value, a name): the message says which and why."""
