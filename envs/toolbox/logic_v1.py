"""Symbolic logic of ``MPGrammar/ToolboxAssembly-v1``: the assembly rule, its language, outcome.

The rule is the scene's, not the demonstrations': each screw fastens a board that has already
been handed over (a screw with no board to fasten is of no use to the person), and each board
takes one screw. So at every point of the assembly the person has received at least as many
boards as screws. With four boards and four screws the valid hand-over orders are the ballot
(Dyck) words of length eight: Catalan(4) = 14 of them, among them the paper's ``BSBSBSBS`` and
``BBSBSBSS`` (``SBSBSBSB``, which hands a screw first, is not valid here).

Pure Python, no MuJoCo.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from envs.logic import Outcome
from envs.toolbox.logic import HANDOVER, ITEMS, KINDS, assembly_outcome

ITEMS_PER_KIND = ITEMS // len(KINDS)


def is_valid_prefix(handed: Sequence[str]) -> bool:
    """Can the handed kinds still be completed to a valid assembly under the v1 rule?

    Args:
        handed: kinds (``"board"``/``"screw"``) in the order the person took them.
    """
    boards = screws = 0
    for kind in handed:
        boards += kind == "board"
        screws += kind == "screw"
        if kind not in KINDS or screws > boards or boards > ITEMS_PER_KIND:
            return False
    return True


def _orders(prefix: tuple[str, ...]) -> list[tuple[str, ...]]:
    if len(prefix) == ITEMS:
        return [prefix]
    orders = []
    for kind in KINDS:
        extended = (*prefix, kind)
        if is_valid_prefix(extended):
            orders.extend(_orders(extended))
    return orders


VALID_ORDERS: tuple[tuple[str, ...], ...] = tuple(_orders(()))
"""The 14 valid hand-over orders (kinds), in lexicographic order of (board < screw)."""

ASSEMBLIES: tuple[tuple[str, ...], ...] = tuple(
    tuple(p for kind in order for p in HANDOVER[kind]) for order in VALID_ORDERS
)
"""The v1 language: each valid order, each item handed as demonstrated
(``take_K close_K give_K open_K home``), 40 primitives each."""


def valid_sequences() -> tuple[tuple[str, ...], ...]:
    """The v1 language (``TaskSpec.language_entry_point``): :data:`ASSEMBLIES`."""
    return ASSEMBLIES


def choose_assembly(scene: object, rng: np.random.Generator) -> tuple[str, ...]:
    """A demonstration for a reset scene: one of the valid assemblies, uniformly at random
    (every v1 situation admits all of them)."""
    return ASSEMBLIES[int(rng.integers(len(ASSEMBLIES)))]


def toolbox_v1_outcome(
    handed_before: Sequence[str],
    handed_after: Sequence[str],
    item_lost: bool = False,
) -> Outcome:
    """Reward and ending of ``ToolboxAssembly-v1`` for one primitive.

    As v0's ``toolbox_outcome`` with the v1 rule: ``1/8`` per item taken while the handed
    kinds are a valid prefix; the first item that breaks the rule earns nothing and terminates
    the episode (``"wrong_order"``); all eight is success; an item off the table ends it.

    Raises:
        ValueError: ``handed_after`` does not extend ``handed_before``.
    """
    return assembly_outcome(handed_before, handed_after, item_lost, is_valid_prefix)
