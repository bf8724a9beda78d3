"""Range checks of command-line values, as argparse ``type=`` functions.

A value out of range is an ``argparse.ArgumentTypeError`` whose message argparse prints after the
flag's name, on one line with exit status 2 (``mpgrammar sample: error: argument --seed: must
be an integer from 0 to 4294967295, got -1``). Seeds are limited to what every consumer takes
(numpy's ``SeedSequence`` takes any non-negative integer, SB3's ``set_random_seed`` only
``[0, 2**32)``).
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from typing import Any

MAX_SEED = 2**32 - 1


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def int_at_least(minimum: int, wording: str = "") -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum`` (message: ``must be at least 1, got 0``)."""

    def parse(text: str) -> int:
        value = _integer(text)
        if value < minimum:
            raise argparse.ArgumentTypeError(
                f"{wording or f'must be at least {minimum}'}, got {value}"
            )
        return value

    parse.__name__ = f"int_at_least_{minimum}"
    return parse


positive_int = int_at_least(1, "must be a positive integer")
non_negative_int = int_at_least(0, "must be a non-negative integer")


def seed(text: str) -> int:
    """An argparse type: a random seed, an integer in ``[0, 2**32)``."""
    value = _integer(text)
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be an integer from 0 to {MAX_SEED}, got {value}")
    return value


def non_negative_float(text: str) -> float:
    """An argparse type: a finite number >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def ppo_setting(text: str) -> tuple[str, Any]:
    """An argparse type: ``KEY=VALUE`` with a JSON value (``learning_rate=1e-3``), a PPO setting."""
    key, equals, value = text.partition("=")
    if not equals or not key:
        raise argparse.ArgumentTypeError(f"{text!r} is not KEY=VALUE")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        raise argparse.ArgumentTypeError(f"{text!r}: VALUE must be a JSON number") from None


def add_ppo_settings(parser: argparse.ArgumentParser) -> None:
    """Add the repeatable ``--set KEY=VALUE`` option (``ppo_setting``) to a training parser."""
    parser.add_argument(
        "--set",
        type=ppo_setting,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a PPO setting of the task's tuned ones (n_steps is per env), e.g. --set "
        "learning_rate=1e-3",
    )
