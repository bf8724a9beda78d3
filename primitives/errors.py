"""The exception a user sees when a primitive, a ProMP file or a library file is at fault."""

from mpgrammar.errors import MPGrammarError


class PrimitiveError(MPGrammarError):
    """Bad primitive input: the message names the file or the primitive at fault.

    Raised for a missing, truncated, foreign or wrong-version file, for arrays of the wrong shape
    and for unknown primitive names.
    """
