"""The grammar as an action mask: feasibility AND the grammar's next-primitive support.

The grammar restricts what an RL agent may try; the agent learns what the task rewards.
:class:`GrammarMaskWrapper` works with any grammar whose terminals are primitives of the env.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from agents.next_primitive import NextPrimitiveModel
from grammar.model import Grammar


class GrammarMaskWrapper(gym.Wrapper):
    """Masks every primitive the grammar gives probability 0 after the episode's history.

    ``action_masks()`` is the wrapped env's feasibility mask AND the support of the grammar's
    next-primitive distribution given the primitives stepped so far in the episode (tracked from
    the actions this wrapper sees; reset on ``reset``). Documented choices:

    - When the grammar's sentence is complete (all mass on ``<end>``) and the episode goes on,
      the next primitive begins a new sentence from the start symbol.
    - When no feasible primitive is in the grammar's support, the mask is the grammar's support
      alone (an infeasible primitive executes safely in the envs and has its consequences), so
      the mask never lets through a primitive outside the grammar's support.
      ``info["grammar_mask_fallback"]`` marks the step.
    - Only when the history has left the grammar's language (someone stepped a masked action)
      is the mask the feasibility mask; ``info["in_grammar"]`` is False from that step on.

    Args:
        env: a primitive-level env with ``unwrapped.primitive_names`` and ``action_masks()``.
        grammar: the grammar; its terminals must be primitives of the env.
    """

    def __init__(self, env: gym.Env, grammar: Grammar) -> None:
        super().__init__(env)
        self.grammar = grammar
        self.model = NextPrimitiveModel(grammar, env.unwrapped.primitive_names)  # type: ignore[attr-defined]
        self._sentence: tuple[int, ...] = ()
        self._in_grammar = True

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self._sentence = ()
        self._in_grammar = True
        return self.env.reset(**kwargs)

    def grammar_support(self) -> NDArray[np.bool_]:
        """``(n_actions,)`` bool: the grammar's support for the next primitive (see class)."""
        if not self._in_grammar:
            return np.zeros(self.model.n_actions, dtype=bool)
        return self.model.continuation(self._sentence)[1] > 0.0

    def action_masks(self) -> NDArray[np.bool_]:
        return self._mask()[0]

    def _mask(self) -> tuple[NDArray[np.bool_], bool]:
        feasible = np.asarray(self.env.get_wrapper_attr("action_masks")(), dtype=bool)
        support = self.grammar_support()
        both = feasible & support
        if both.any():
            return both, False
        return (support, True) if support.any() else (feasible, True)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        index = int(np.asarray(action).reshape(-1)[0])
        fallback = self._mask()[1]
        base, probs = self.model.continuation(self._sentence)
        if self._in_grammar and probs[index] > 0.0:
            self._sentence = base + (index,)
        else:
            self._in_grammar = False
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info, in_grammar=self._in_grammar, grammar_mask_fallback=fallback)
        return obs, float(reward), terminated, truncated, info
