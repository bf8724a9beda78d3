"""The main job, end to end on one task: the pipeline behind ``mpgrammar demo`` / ``make demo``.

It lives on the top floor because it is the one job that runs every package in turn (recording in
``envs``, the library in ``primitives``, induction in ``grammar``, the PCFG policy of ``agents``,
rendering in ``envs``): it is no agent kind nor anything every kind shares (``agents``), and no
study either (no grid of seeds and agents, no settings table, no results page: one run that
shows the pipeline works).

Scripted demonstrations in MuJoCo -> the ProMP library learned from them -> a grammar induced by
MCMC from the labelled sequences (the paper's settings for the task, merges restricted by the
library's ``can_follow`` relation) -> the PCFG policy executing the task in the registered env
with that library -> a GIF of one episode.

Every step writes its files into ``out_dir`` as it finishes, so an interruption keeps what is
done.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.evaluation import EvaluationResult, evaluate_agent
from agents.induction import paper_settings
from agents.pcfg_policy import PCFGPolicy
from envs.registry import get_task, load_entry_point, make_env
from envs.rendering import opengl_unavailable_reason
from envs.video import record_episode, save_video
from grammar.demos import read_demos
from grammar.induction import induce
from grammar.model import Grammar
from grammar.naming import name_nonterminals
from grammar.sampling import sample
from grammar.text import write_grammar


@dataclass(frozen=True)
class MainJobResult:
    """What the main job produced.

    Attributes:
        task: ``"tictactoe"`` or ``"toolbox"``.
        demos_path: the labelled sequences (DEMOS format).
        library_path: the learned primitive library.
        grammar: the induced grammar (readable nonterminal names).
        grammar_path: that grammar in the text format.
        trace_path: the induction's JSONL trace.
        accepted: accepted MCMC proposals.
        log_posterior: the induced grammar's log posterior (grammar-poisson).
        evaluation: the PCFG policy's episodes in the env.
        gif_path: one episode rendered, or None when rendering is unavailable.
    """

    task: str
    demos_path: Path
    library_path: Path
    grammar: Grammar
    grammar_path: Path
    trace_path: Path
    accepted: int
    log_posterior: float
    evaluation: EvaluationResult
    gif_path: Path | None


def run_main_job(
    task: str,
    out_dir: str | Path,
    seed: int = 0,
    episodes: int = 20,
    iterations: int = 400,
    gif: bool = True,
    log: Callable[[str], None] = print,
) -> MainJobResult:
    """Run the whole pipeline on ``task``.

    Args:
        task: a registered task's name: ``"tictactoe"`` (16 demonstrations) or ``"toolbox"``
            (3), as in the paper, or another task, recorded by its own recorder
            (``TaskSpec.record_and_learn``) with its ``n_demos``.
        out_dir: where every file goes (created).
        seed: seeds the demonstrations, the induction and the evaluation episodes.
        episodes: evaluation episodes of the PCFG policy.
        iterations: MCMC iterations.
        gif: render one episode into ``<out_dir>/<task>_episode.gif``.
        log: receives one line per step (progress output).

    Raises:
        EnvError: unknown task.
        EnvError: a demonstration keeps failing in physics.
    """
    spec = get_task(task)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    log(f"[1/4] recording {spec.n_demos} scripted {task} demonstrations in MuJoCo")
    recorded = spec.record_and_learn(
        spec.n_demos,
        seed,
        out,
        progress=lambda done, total, labels: log(f"      {done}/{total}: {' '.join(labels)}"),
    )
    library = recorded.library
    relation = library.follow_relation()
    log(
        f"      library: {len(library.names)} ProMPs -> {recorded.library_path}; "
        f"can_follow holds for {len(relation)} ordered pairs"
    )

    log(f"[2/4] inducing a grammar by MCMC ({iterations} iterations, grammar-poisson prior)")
    demos = read_demos(recorded.demos_path)
    settings = paper_settings(task, seed, iterations, can_follow=relation)
    trace_path = out / f"{task}_induction.jsonl"
    grammar_path = out / f"{task}_grammar.pcfg"
    induced = induce(demos, settings, trace_path=trace_path, best_path=grammar_path)
    grammar = name_nonterminals(induced.grammar)
    write_grammar(grammar, grammar_path)
    log(
        f"      accepted {induced.accepted} of {iterations}; best log posterior "
        f"{induced.log_posterior:.3f} -> {grammar_path}"
    )

    library_path = recorded.library_path
    env_class = load_entry_point(spec.env_entry_point)
    uncovered = [name for name in getattr(env_class, "primitive_order", ()) if name not in library]
    if uncovered:
        # A few demonstrations in random situations need not show every primitive (a v1 task's
        # cells); the grammar is still the one induced here, the ProMPs the shipped library's.
        library_path = spec.library_path
        log(
            f"      the {spec.n_demos} demonstrations do not show {', '.join(uncovered)}: the "
            f"policy runs on the shipped library {library_path}"
        )
    log(f"[3/4] the PCFG policy in {spec.env_id}: {episodes} episodes")
    env = make_env(spec.env_id, library_path=str(library_path))
    try:
        names = env.unwrapped.primitive_names
        policy = PCFGPolicy(grammar, names, rng=np.random.default_rng(seed))
        evaluation = evaluate_agent(policy, env, episodes, seed=seed, language=spec.language)
    finally:
        env.close()
    log(
        f"      success {evaluation.successes}/{evaluation.episodes} "
        f"({evaluation.success_rate:.0%}, 95% CI {evaluation.success_low:.2f}-"
        f"{evaluation.success_high:.2f}); distinct successful sequences "
        f"{evaluation.distinct_valid}/{evaluation.language_size}"
    )

    gif_path = None
    if gif:
        log("[4/4] rendering one episode of the policy")
        gif_path = _render_episode(spec.env_id, library_path, grammar, seed, out, task)
        log(f"      {gif_path}" if gif_path else "      skipped: no OpenGL backend for MuJoCo")
    return MainJobResult(
        task,
        recorded.demos_path,
        recorded.library_path,
        grammar,
        grammar_path,
        trace_path,
        induced.accepted,
        induced.log_posterior,
        evaluation,
        gif_path,
    )


def _render_episode(
    env_id: str, library_path: Path, grammar: Grammar, seed: int, out: Path, task: str
) -> Path | None:
    """One episode of the policy's sentence as a GIF; None when MuJoCo cannot render here."""
    # Probed in a child process: without a backend, GLFW aborts this process instead of raising.
    if opengl_unavailable_reason() is not None:
        return None
    env = make_env(env_id, library_path=str(library_path), render_mode="rgb_array")
    try:
        # The open-loop policy's choice: one sentence of the grammar, executed from reset.
        sentence = sample(grammar, np.random.default_rng(seed))
        frames = record_episode(env, sentence, seed=seed)
    finally:
        env.close()
    return save_video(frames, out / f"{task}_episode.gif")
