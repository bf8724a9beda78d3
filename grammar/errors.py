"""The exception a user sees when a grammar, a sequence or a demonstration file is at fault."""

from mpgrammar.errors import MPGrammarError


class GrammarError(MPGrammarError):
    """Bad grammar input: the message names the file, line, rule or symbol at fault.

    Args:
        message: what is wrong, naming the rule or symbol.
        rule: the nonterminal whose rule is at fault, when there is one; the text reader uses it
            to name the line.
    """

    def __init__(self, message: str, rule: str | None = None) -> None:
        super().__init__(message)
        self.rule = rule
