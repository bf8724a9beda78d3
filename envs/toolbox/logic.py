"""Symbolic logic of the toolbox assembly: the primitives, the valid orders, the outcome.

Pure Python, no MuJoCo: ``envs.toolbox.env`` reduces the physical state after each primitive to
the kinds of the items the person has taken and asks :func:`toolbox_outcome` what they mean.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from envs.logic import Outcome

PRIMITIVES: tuple[str, ...] = (
    "take_board",
    "take_screw",
    "give_board",
    "give_screw",
    "home",
    "close_board",
    "open_board",
    "close_screw",
    "open_screw",
)
"""The action order of ``MPGrammar/ToolboxAssembly-v0``: action ``i`` executes ``names[i]``."""

KINDS: tuple[str, ...] = ("board", "screw")
"""The kinds of toolbox items, in the order the observation's per-kind entries use."""

ORDERS: tuple[str, ...] = ("BSBSBSBS", "SBSBSBSB", "BBSBSBSS")
"""The three demonstrated hand-over orders (paper Section V-B), B a board and S a screw."""

VALID_ORDERS: tuple[tuple[str, ...], ...] = tuple(
    tuple("board" if letter == "B" else "screw" for letter in order) for order in ORDERS
)
"""The demonstrated hand-over orders as kinds, any of which is a valid assembly."""

ITEMS = 8
"""Items handed over in a complete assembly: four boards and four screws."""

HANDOVER: dict[str, tuple[str, ...]] = {
    kind: (f"take_{kind}", f"close_{kind}", f"give_{kind}", f"open_{kind}", "home")
    for kind in KINDS
}
"""The primitives that hand one item of a kind over, as demonstrated."""

DEMONSTRATED_ASSEMBLIES: tuple[tuple[str, ...], ...] = tuple(
    tuple(p for letter in order for p in HANDOVER["board" if letter == "B" else "screw"])
    for order in ORDERS
)
"""The three demonstrated assemblies (40 primitives each), in the order of :data:`ORDERS`."""


def is_valid_prefix(handed: Sequence[str]) -> bool:
    """Is the sequence of handed item kinds a prefix of one of the valid orders?

    Args:
        handed: kinds (``"board"``/``"screw"``) in the order the person took them.
    """
    n = len(handed)
    return any(tuple(handed) == order[:n] for order in VALID_ORDERS)


def toolbox_outcome(
    handed_before: Sequence[str], handed_after: Sequence[str], item_lost: bool = False
) -> Outcome:
    """Reward and ending of ``ToolboxAssembly`` for one primitive.

    Each item that reaches the person earns ``1/8`` while the handed sequence is still a prefix
    of a valid order; the first item that breaks every valid order earns nothing and terminates
    the episode. All eight handed in a valid order is success. An item that fell off the table
    (``item_lost``) makes a complete assembly impossible and terminates the episode with 0.

    Args:
        handed_before: kinds handed over before the primitive.
        handed_after: kinds handed over after it (``handed_before`` extended).
        item_lost: an item left the table (fell to the floor).

    Raises:
        ValueError: ``handed_after`` does not extend ``handed_before``.
    """
    return assembly_outcome(handed_before, handed_after, item_lost, is_valid_prefix)


def assembly_outcome(
    handed_before: Sequence[str],
    handed_after: Sequence[str],
    item_lost: bool,
    valid_prefix: Callable[[Sequence[str]], bool],
) -> Outcome:
    """The outcome of :func:`toolbox_outcome` under an assembly rule ``valid_prefix`` (v0's
    three orders, or v1's ballot rule).

    Raises:
        ValueError: ``handed_after`` does not extend ``handed_before``.
    """
    if tuple(handed_after[: len(handed_before)]) != tuple(handed_before):
        raise ValueError("toolbox_outcome: handed items cannot be taken back")
    handover = 0.0
    for n in range(len(handed_before) + 1, len(handed_after) + 1):
        if not valid_prefix(handed_after[:n]):
            return Outcome({"handover": handover}, terminated=True, reason="wrong_order")
        handover += 1.0 / ITEMS
    if len(handed_after) == ITEMS:
        return Outcome({"handover": handover}, terminated=True, success=True, reason="assembled")
    if item_lost:
        return Outcome({"handover": handover}, terminated=True, reason="item_off_table")
    return Outcome({"handover": handover})
