"""The ``beam`` baseline: the model-merging beam-search grammar (``grammar/beam.py``) as a policy.

The beam search (best-first over merge and chunk under the same posterior as the MCMC, the
baseline the paper argues against) induces a grammar from the demonstrations; the agent is a
:class:`agents.pcfg_policy.PCFGPolicy` over it with ``kind="beam"``, so it predicts, masks,
falls back, saves (``grammar.pcfg`` + ``agent.json``), loads (``PCFGPolicy.load``) and
enumerates its language (``language(max_length)``) exactly as the PCFG agent does.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.induction import library_follow_relation, paper_settings
from agents.pcfg_policy import PCFGPolicy
from agents.registry import BuildRequest, BuiltAgent
from envs.registry import get_task
from grammar.induction import InductionSettings, induce


def beam_settings(task: str, seed: int) -> InductionSettings:
    """The paper's prior and hyper-parameters for ``task`` (as the PCFG agent's), beam search."""
    return replace(paper_settings(task, seed), search="beam")


def build_beam(
    demonstrations: Sequence[Sequence[str]],
    env: gym.Env,
    seed: int,
    settings: InductionSettings | None = None,
    **options: Any,
) -> PCFGPolicy:
    """The beam-search grammar of ``demonstrations`` as a policy for ``env``.

    Args:
        demonstrations: primitive-name sequences.
        env: the env the agent will act in (its ``unwrapped.primitive_names`` are read, and,
            when ``settings`` is None, its ``unwrapped.task`` for :func:`beam_settings`).
        seed: seeds the agent's sampling (the search itself is deterministic).
        settings: the induction settings (their ``search`` is set to ``"beam"``).
        options: ``use_masks``, ``mode`` of :class:`PCFGPolicy`.

    Raises:
        AgentError: no paper settings for the env's task (pass ``settings``), or a grammar
            terminal that is not a primitive of the env.
    """
    unwrapped: Any = env.unwrapped
    if settings is None:
        settings = beam_settings(str(getattr(unwrapped, "task", "")), seed)
    grammar = induce([tuple(d) for d in demonstrations], replace(settings, search="beam")).grammar
    return PCFGPolicy(
        grammar, unwrapped.primitive_names, rng=np.random.default_rng(seed), kind="beam", **options
    )


def build(request: BuildRequest) -> BuiltAgent:
    """The ``beam`` kind's ``build`` (``agents.registry``): the beam search over
    ``request.demonstrations`` with the settings the ``pcfg`` kind's induction uses (the paper's
    for the task, merges restricted by the shipped library's ``can_follow``), saved in
    ``request.out_dir/agent``. It takes no env step; its cost is the demonstrations and the
    search's seconds.

    Raises:
        EnvError: ``request.task`` is not a registered task.
    """
    task = get_task(request.task)
    started = time.perf_counter()
    settings = replace(
        beam_settings(task.name, request.seed),
        can_follow=library_follow_relation(task.library_path),
    )
    grammar = induce([tuple(d) for d in request.demonstrations], settings).grammar
    seconds = time.perf_counter() - started
    policy = PCFGPolicy(
        grammar, request.primitive_names, rng=np.random.default_rng(request.seed), kind="beam"
    )
    policy.save(request.out_dir / "agent")
    return BuiltAgent(policy, demonstrations=len(request.demonstrations), wall_clock_s=seconds)


def load(path: Path, rng: np.random.Generator | None = None) -> PCFGPolicy:
    """The ``beam`` kind's loader (``agents.registry``)."""
    return PCFGPolicy.load(path, rng)
