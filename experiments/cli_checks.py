"""Checks of command-line values whose message names the flag (the libraries' name arguments)."""

from __future__ import annotations

from mpgrammar.errors import MPGrammarError


class UsageError(MPGrammarError):
    """A command-line value out of range: the message names the flag."""


def check_at_least(value: int, minimum: int, flag: str, wording: str = "") -> int:
    """``value`` if it is at least ``minimum``.

    Raises:
        UsageError: ``--n must be at least 1, got 0`` (or ``flag wording, got value``).
    """
    if value < minimum:
        raise UsageError(f"{flag} {wording or f'must be at least {minimum}'}, got {value}")
    return value
