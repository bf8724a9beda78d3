"""The ``replay`` baseline: replay a demonstration consistent with what was executed so far.

A prefix tree of the demonstrations (:class:`agents.demonstration_policy.PrefixCountModel` with
the whole sentence as context). At each step the candidates are the demonstrations whose first
primitives are those executed in the current sentence and whose next primitive the mask allows;
the agent chooses among their next primitives in proportion to how many demonstrations continue
with each (``deterministic``: the most frequent, the lowest index on ties). Documented choices
(those of every :class:`agents.sequence_policy.SequencePolicy`):

- A demonstration that is complete while the episode goes on is followed by a new one from the
  root (a completed demonstration that is also the start of a longer one continues that one).
- When no demonstration is consistent (the executed primitives left every demonstration, or
  the mask allows no demonstrated continuation), the agent chooses uniformly among the feasible
  primitives, counts a fallback step, and starts again from the root at the next step.

Its language is exactly the set of distinct demonstrations, each with its relative frequency:
``language(max_length)`` enumerates it (the demonstrations of at most ``max_length``
primitives).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents.demonstration_policy import DemonstrationPolicy


class ReplayAgent(DemonstrationPolicy):
    """Replays demonstrations consistent with the executed primitives and the mask.

    Args and errors: those of :class:`agents.demonstration_policy.DemonstrationPolicy`.
    """

    default_kind = "replay"
    format_name = "mpgrammar.replay_agent"

    def context_length(self) -> int | None:
        return None


build_replay = ReplayAgent.build
"""``build_replay(demonstrations, env, seed, **options)``: see :meth:`DemonstrationPolicy.build`."""

build = ReplayAgent.build_for
"""The ``replay`` kind's ``build(request) -> BuiltAgent`` (``agents.registry``)."""


def load(path: Path, rng: np.random.Generator | None = None) -> ReplayAgent:
    """The ``replay`` kind's loader (``agents.registry``)."""
    return ReplayAgent.load(path, rng)
