"""The PCFG agent's training: grammar induction from a task's demonstrations.

The paper's hyper-parameters per task (Section V; issue 3): tic-tac-toe eta_calR = 5,
eta_R = 2, eta_r = 3, every eta_op = 1; toolbox eta_calR = 9, eta_R = 2, eta_r = 2,
eta_op = 1 for split and merge and 2 for chunk and insert; 400 MCMC iterations, the
``grammar-poisson`` prior. The merge continuity relation is not used (every merge allowed).
"""

from __future__ import annotations

from collections.abc import Sequence

from agents.errors import AgentError
from grammar.induction import InductionSettings, induce
from grammar.model import Grammar

PAPER_SETTINGS: dict[str, dict[str, object]] = {
    "tictactoe": {
        "eta_rules": 5.0,
        "eta_productions": 2.0,
        "eta_length": 3.0,
        "operator_weights": {"merge": 1.0, "split": 1.0, "chunk": 1.0, "insert": 1.0},
    },
    "toolbox": {
        "eta_rules": 9.0,
        "eta_productions": 2.0,
        "eta_length": 2.0,
        "operator_weights": {"merge": 1.0, "split": 1.0, "chunk": 2.0, "insert": 2.0},
    },
}


def induce_from_demonstrations(
    task: str, demos: Sequence[Sequence[str]], seed: int, iterations: int = 400
) -> Grammar:
    """The best grammar of one MCMC chain with the paper's settings for ``task``.

    Raises:
        AgentError: no paper settings for ``task``.
    """
    if task not in PAPER_SETTINGS:
        raise AgentError(f"no induction settings for task {task!r}")
    settings = InductionSettings(
        prior="grammar-poisson",
        iterations=iterations,
        seed=seed,
        chains=1,
        **PAPER_SETTINGS[task],  # type: ignore[arg-type]
    )
    return induce([tuple(d) for d in demos], settings).grammar
