"""The documented size limits on what a user loads, checked before any work starts.

Every reader checks its input against these limits before it spends memory or time on it, and a
breach is a :class:`LimitError` (one line, exit status 2 on the command line) that names the
file, the limit, its value and the environment variable that raises it::

    demos.txt:1: demonstration of 200000 primitives exceeds the limit of 1000
    (raise it with MPGRAMMAR_MAX_DEMO_LENGTH=N)

=================================== =========== ============================================
variable                            default     what it bounds
=================================== =========== ============================================
``MPGRAMMAR_MAX_FILE_BYTES``        16 MiB      a text file (grammar, DEMOS, follow relation,
                                                agent.json), from its size before reading
``MPGRAMMAR_MAX_DEMO_LENGTH``       1,000       primitives of one demonstration (a DEMOS
                                                line, ``--seq``, ``--prefix``)
``MPGRAMMAR_MAX_DEMOS_PRIMITIVES``  1,000,000   primitives of all demonstrations of a file
``MPGRAMMAR_MAX_INDUCTION_SYMBOLS`` 30,000,000  the induction's chunk domain: the sum over the
                                                demonstrations of L (L - 1) (L + 4) / 6
``MPGRAMMAR_MAX_INDUCTION_DEMOS``   1,000       distinct demonstrations of an induction
``MPGRAMMAR_MAX_GRAMMAR_SYMBOLS``   200,000     right-hand-side symbols of a grammar
``MPGRAMMAR_MAX_ARRAY_BYTES``       256 MiB     the arrays of an npz file or of a policy's
                                                weights, uncompressed (from the zip headers,
                                                before any array is read)
``MPGRAMMAR_MAX_JSON_DEPTH``        32          nesting of a JSON document
=================================== =========== ============================================

The induction's memory. The chunk operator's domain (``grammar.operators.chunk.chunk_domain``)
holds every distinct contiguous subsequence of length >= 2 of every production; the initial grammar
has one production per demonstration, so a demonstration of L primitives contributes up to
L (L - 1) / 2 subsequences of L (L - 1) (L + 4) / 6 symbols in all (:func:`induction_symbols`),
about 8.5 bytes each: memory and time per iteration grow with the cube of the longest
demonstration. Measured by ``mpgrammar bench induction`` (one iteration, one random
demonstration over 50 terminals, peak above the process's base): 500 primitives 170 MB and 3 s,
1,000 primitives 1.3 GB and 13 s (with the limit raised), 2,000 primitives would need about
11 GB. ``MPGRAMMAR_MAX_INDUCTION_SYMBOLS`` bounds that sum, so with the defaults the induction's
chunk domain stays within about 250 MB (a single demonstration of at most 563 primitives, or
e.g. 1,000 demonstrations of 55). The merge operator's domain holds every pair of nonterminals,
and the initial grammar has one nonterminal per distinct demonstration: it grows with the
square of their number (8,000 distinct demonstrations of 10 primitives exhaust 4 GB in the first
iteration), hence ``MPGRAMMAR_MAX_INDUCTION_DEMOS``. The worst case within both defaults, 1,000
distinct random demonstrations of 55 primitives, peaks at about 480 MB above the process's base
(25 s per iteration), which is the stated bound of the induction's memory at the defaults.
Repetitive demonstrations have fewer distinct subsequences and cost less than the bound.

A limit is a positive integer; an environment variable that is not one is itself a
:class:`LimitError`. Standard library only (``grammar`` and ``primitives`` import it).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from mpgrammar.errors import MPGrammarError


class LimitError(MPGrammarError):
    """An input is larger than a documented limit: the message names it and how to raise it."""


@dataclass(frozen=True, slots=True)
class Limit:
    """One documented limit.

    Args:
        variable: the environment variable that overrides ``default``.
        default: the limit when the variable is unset.
        unit: what is counted, for messages (``"bytes"``, ``"primitives"``).
    """

    variable: str
    default: int
    unit: str

    @property
    def value(self) -> int:
        """The limit in force: the environment variable's value, else ``default``.

        Raises:
            LimitError: the variable is set to something other than a positive integer.
        """
        raw = os.environ.get(self.variable)
        if raw is None or not raw.strip():
            return self.default
        try:
            value = int(raw.strip().replace("_", ""))
        except ValueError:
            value = 0
        if value < 1:
            raise LimitError(f"{self.variable} must be a positive integer, got {raw!r}")
        return value

    def check(
        self, amount: int, where: str, what: str, detail: str = "", at_least: bool = False
    ) -> None:
        """Raise if ``amount`` exceeds the limit.

        Args:
            amount: the size of the input, in ``unit``.
            where: the file (and line) at fault, the start of the message.
            what: what is too large (``"demonstration"``, ``"grammar"``).
            detail: appended to the message after ``"; "``.
            at_least: ``amount`` is a count stopped early (``"of at least N"``).

        Raises:
            LimitError: ``where: what of N unit exceeds the limit of M (raise it with VAR=N)``.
        """
        limit = self.value
        if amount > limit:
            raise LimitError(
                f"{where}: {what} of {'at least ' if at_least else ''}{amount} {self.unit} "
                f"exceeds the limit of {limit} "
                f"(raise it with {self.variable}=N)" + (f"; {detail}" if detail else "")
            )


MAX_FILE_BYTES = Limit("MPGRAMMAR_MAX_FILE_BYTES", 16 << 20, "bytes")
MAX_DEMO_LENGTH = Limit("MPGRAMMAR_MAX_DEMO_LENGTH", 1_000, "primitives")
MAX_DEMOS_PRIMITIVES = Limit("MPGRAMMAR_MAX_DEMOS_PRIMITIVES", 1_000_000, "primitives")
MAX_INDUCTION_SYMBOLS = Limit("MPGRAMMAR_MAX_INDUCTION_SYMBOLS", 30_000_000, "symbols")
MAX_INDUCTION_DEMOS = Limit("MPGRAMMAR_MAX_INDUCTION_DEMOS", 1_000, "distinct demonstrations")
MAX_GRAMMAR_SYMBOLS = Limit("MPGRAMMAR_MAX_GRAMMAR_SYMBOLS", 200_000, "right-hand-side symbols")
MAX_ARRAY_BYTES = Limit("MPGRAMMAR_MAX_ARRAY_BYTES", 256 << 20, "bytes uncompressed")
MAX_JSON_DEPTH = Limit("MPGRAMMAR_MAX_JSON_DEPTH", 32, "levels")

LIMITS: tuple[Limit, ...] = (
    MAX_FILE_BYTES,
    MAX_DEMO_LENGTH,
    MAX_DEMOS_PRIMITIVES,
    MAX_INDUCTION_SYMBOLS,
    MAX_INDUCTION_DEMOS,
    MAX_GRAMMAR_SYMBOLS,
    MAX_ARRAY_BYTES,
    MAX_JSON_DEPTH,
)
"""Every limit, in the order of the table above."""


def induction_symbols(lengths: list[int] | tuple[int, ...]) -> int:
    """Symbols in all contiguous subsequences of length >= 2 of sequences of these lengths.

    A sequence of L symbols has L - k + 1 subsequences of length k, so
    ``sum_{k=2..L} k (L - k + 1) = L (L - 1) (L + 4) / 6`` symbols; the module docstring says
    what that bounds.
    """
    return sum(length * (length - 1) * (length + 4) // 6 for length in lengths)
