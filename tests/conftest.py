"""Shared pytest configuration and fixtures.

Headless rendering: MuJoCo reads ``MUJOCO_GL`` when it is first imported, and with ``osmesa`` but
no libOSMesa the import itself fails; so OSMesa is chosen only where the library exists.
Elsewhere the variable stays as the user set it and the rendering tests skip with the reason.

Physics-free primitive-level envs for the agents' and the studies' tests, and a language
oracle: the symbolic envs have the interface of the registered MuJoCo tasks (Discrete primitive
actions in ``unwrapped.primitive_names`` order, a Box observation, ``action_masks()``
feasibility, ``info["is_success"]``, ``info["primitive"]``, ``info["physics_steps"]``) but no
physics, so the agents can be tested in milliseconds. They are registered under
``MPGrammarTest/``.
"""

from __future__ import annotations

import ctypes.util
import os

if "MUJOCO_GL" not in os.environ and ctypes.util.find_library("OSMesa"):
    os.environ["MUJOCO_GL"] = "osmesa"


import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from envs.tictactoe.logic import PRIMITIVES as TICTACTOE_PRIMITIVES
from envs.toolbox.logic import ORDERS as TOOLBOX_ORDERS
from envs.toolbox.logic import PRIMITIVES as TOOLBOX_PRIMITIVES
from grammar.model import Grammar
from grammar.text import read_grammar

TICTACTOE_DATA = Path(__file__).resolve().parents[1] / "envs" / "tictactoe" / "data"
TOOLBOX_DATA = Path(__file__).resolve().parents[1] / "envs" / "toolbox" / "data"
PHYSICS_STEPS_PER_PRIMITIVE = 100  # a made-up constant so that the step counting is testable

# The registered tasks' action orders (the logic modules are pure Python: no physics).
TICTACTOE_NAMES = TICTACTOE_PRIMITIVES
TOOLBOX_NAMES = TOOLBOX_PRIMITIVES


class _SymbolicEnv(gym.Env):
    """Shared bookkeeping: the previous primitive one-hot plus task facts as observation."""

    primitive_names: tuple[str, ...] = ()
    max_primitives = 10
    n_facts = 0

    def __init__(self) -> None:
        n = len(self.primitive_names)
        self.action_space = spaces.Discrete(n)
        self.observation_space = spaces.Box(0.0, 1.0, (n + self.n_facts,), dtype=np.float32)
        self._previous = -1
        self._count = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._previous, self._count = -1, 0
        self._reset_task()
        return self._obs(), {}

    def step(self, action):
        action = int(action)
        name = self.primitive_names[action]
        reward, terminated, success = self._execute(name)
        self._previous = action
        self._count += 1
        truncated = not terminated and self._count >= self.max_primitives
        info = {
            "is_success": success,
            "primitive": name,
            "physics_steps": PHYSICS_STEPS_PER_PRIMITIVE,
        }
        return self._obs(), reward, terminated, truncated, info

    def _obs(self) -> np.ndarray:
        obs = np.zeros(self.observation_space.shape, dtype=np.float32)
        if self._previous >= 0:
            obs[self._previous] = 1.0
        obs[len(self.primitive_names) :] = self._facts()
        return obs


class SymbolicTicTacToe(_SymbolicEnv):
    """A turn: pick a stone (near/far), close, place (left/right), open, home."""

    primitive_names = TICTACTOE_NAMES
    max_primitives = 10
    n_facts = 4

    def _reset_task(self) -> None:
        self.at = "home"
        self.closed = self.holding = False
        self.stone_in_cell = False

    def _facts(self) -> np.ndarray:
        return np.array(
            [self.closed, self.holding, self.stone_in_cell, self.at == "home"], dtype=np.float32
        )

    def action_masks(self) -> np.ndarray:
        empty_open = not self.closed and not self.holding
        rules = {
            "pick_near": empty_open and not self.stone_in_cell,
            "pick_far": empty_open and not self.stone_in_cell,
            "place_left": self.holding,
            "place_right": self.holding,
            "home": True,
            "close": empty_open,
            "open": self.closed,
        }
        return np.array([rules[name] for name in self.primitive_names], dtype=bool)

    def _execute(self, name: str) -> tuple[float, bool, bool]:
        if name.startswith("pick_") or name.startswith("place_") or name == "home":
            self.at = name
        elif name == "close":
            self.closed = True
            self.holding = self.at.startswith("pick_")
        elif name == "open":
            if self.holding and self.at.startswith("place_"):
                self.stone_in_cell = True
            self.closed = self.holding = False
        if self.stone_in_cell and not self.closed and self.at == "home":
            return 1.0, True, True
        return 0.0, False, False


class SymbolicToolbox(_SymbolicEnv):
    """Hand eight items over in one of the three valid orders; each item: take close give open."""

    primitive_names = TOOLBOX_NAMES
    max_primitives = 60
    n_facts = 5

    def _reset_task(self) -> None:
        self.at = "home"
        self.closed = False
        self.held: str | None = None
        self.handed: list[str] = []

    def _facts(self) -> np.ndarray:
        boards = self.handed.count("B") / 4
        screws = self.handed.count("S") / 4
        return np.array(
            [self.closed, self.held == "B", self.held == "S", boards, screws], dtype=np.float32
        )

    def action_masks(self) -> np.ndarray:
        empty_open = not self.closed and self.held is None
        mask = []
        for name in self.primitive_names:
            if name.startswith("take_") or name.startswith("close_"):
                mask.append(empty_open)
            elif name.startswith("give_"):
                mask.append(self.held is not None)
            elif name.startswith("open_"):
                mask.append(self.closed)
            else:
                mask.append(True)
        return np.array(mask, dtype=bool)

    def _execute(self, name: str) -> tuple[float, bool, bool]:
        kind = {"board": "B", "screw": "S"}.get(name.split("_")[-1], "")
        if name.startswith("take_") or name.startswith("give_") or name == "home":
            self.at = name
        elif name.startswith("close_"):
            self.closed = True
            self.held = kind if self.at == f"take_{name.split('_')[1]}" else None
        elif name.startswith("open_"):
            item, self.held, self.closed = self.held, None, False
            if item is not None and self.at.startswith("give_"):
                self.handed.append(item)
                prefix = "".join(self.handed)
                if not any(order.startswith(prefix) for order in TOOLBOX_ORDERS):
                    return 0.0, True, False
                return 1.0 / 8, len(self.handed) == 8, len(self.handed) == 8
        return 0.0, False, False


gym.register("MPGrammarTest/SymbolicTicTacToe-v0", entry_point=SymbolicTicTacToe)
gym.register("MPGrammarTest/SymbolicToolbox-v0", entry_point=SymbolicToolbox)


def tictactoe_language() -> set[tuple[str, ...]]:
    return {
        (pick, "close", place, "open", "home")
        for pick in ("pick_near", "pick_far")
        for place in ("place_left", "place_right")
    }


def toolbox_language() -> set[tuple[str, ...]]:
    item = {
        "B": ("take_board", "close_board", "give_board", "open_board", "home"),
        "S": ("take_screw", "close_screw", "give_screw", "open_screw", "home"),
    }
    return {tuple(p for letter in order for p in item[letter]) for order in TOOLBOX_ORDERS}


def enumerate_language(grammar: Grammar, limit: int = 10_000) -> dict[tuple[str, ...], float]:
    """Every sentence of a finite-language grammar with its probability (sum over derivations).

    The oracle for the prefix distribution: brute-force leftmost expansion, independent of the
    Earley parser.
    """
    rules = grammar.rules()
    sentences: dict[tuple[str, ...], float] = {}
    stack: list[tuple[tuple[str, ...], tuple[str, ...], float]] = [((), (grammar.start,), 1.0)]
    while stack:
        done, pending, prob = stack.pop()
        if not pending:
            sentences[done] = sentences.get(done, 0.0) + prob
            continue
        head, rest = pending[0], pending[1:]
        if head not in rules:
            stack.append((done + (head,), rest, prob))
            continue
        for production in rules[head]:
            if production.prob > 0.0:
                stack.append((done, production.rhs + rest, prob * production.prob))
        if len(stack) > limit:
            raise RuntimeError("language too large for the oracle")
    return sentences


def oracle_next_distribution(
    language: dict[tuple[str, ...], float], prefix: tuple[str, ...]
) -> dict[str, float]:
    """P(next symbol | prefix) and P(<end> | prefix) from an enumerated language."""
    total = math.fsum(p for s, p in language.items() if s[: len(prefix)] == prefix)
    answer: dict[str, float] = {}
    for sentence, prob in language.items():
        if sentence[: len(prefix)] != prefix:
            continue
        key = sentence[len(prefix)] if len(sentence) > len(prefix) else "<end>"
        answer[key] = answer.get(key, 0.0) + prob / total
    return answer


@pytest.fixture
def tictactoe_grammar() -> Grammar:
    return read_grammar(TICTACTOE_DATA / "tictactoe_fig4b.pcfg")


@pytest.fixture
def toolbox_grammar() -> Grammar:
    return read_grammar(TOOLBOX_DATA / "toolbox_fig8.pcfg")


@pytest.fixture
def oracle():
    """The brute-force prefix-distribution oracle: ``oracle(grammar, prefix) -> dict``."""

    def next_distribution(grammar: Grammar, prefix: tuple[str, ...]) -> dict[str, float]:
        return oracle_next_distribution(enumerate_language(grammar), tuple(prefix))

    return next_distribution


@pytest.fixture
def derivations():
    """The brute-force language oracle: ``derivations(grammar) -> {sentence: probability}``."""
    return enumerate_language


@pytest.fixture
def languages() -> dict[str, set[tuple[str, ...]]]:
    return {
        "MPGrammarTest/SymbolicTicTacToe-v0": tictactoe_language(),
        "MPGrammarTest/SymbolicToolbox-v0": toolbox_language(),
    }


def run_masked_episode(agent: Any, env: gym.Env, seed: int) -> tuple[Any, dict[str, Any]]:
    """One closed-loop episode of a sequence policy from ``env.reset(seed=seed)``, sampling
    under the env's masks; returns the policy's last state (one env) and the last ``info``.

    Raises:
        AssertionError: the policy chose a masked primitive.
    """
    obs, _ = env.reset(seed=seed)
    state, start, done, info = None, True, False, {}
    while not done:
        mask = env.unwrapped.action_masks()  # type: ignore[attr-defined]
        action, state = agent.predict(obs, state, np.array([start]), False, mask)
        assert mask[int(action)], "a masked primitive was chosen"
        start = False
        obs, _, terminated, truncated, info = env.step(int(action))
        done = terminated or truncated
    return state[0], info


@pytest.fixture
def masked_episode():  # type: ignore[no-untyped-def]
    """``masked_episode(agent, env, seed) -> (state, info)``: :func:`run_masked_episode`."""
    return run_masked_episode
