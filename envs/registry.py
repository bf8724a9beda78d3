"""The one list of tasks: every other place (Gymnasium registration, the CLI's choices, recording,
``reproduce``, the studies, the benchmarks) derives what it knows of a task from here, the
paper's grammar-induction settings of a task included (:class:`PaperSettings`).

A task spec says what the task is: its IDs and entry points, its episode limit, its
demonstrations and language, its paper settings, its twin. What a study spends on it (budgets,
compared agents, CI's bars, tuned hyper-parameters) is that study's settings, keyed by the task's
name, in the study's home (``experiments/studies/``).

A task is one folder ``envs/<task>/`` whose ``__init__.py`` defines ``TASKS``: a tuple of
:class:`TaskSpec`, one per registered env version. The folder's ``__init__`` holds plain data and
entry-point strings only, so listing the tasks imports neither MuJoCo nor a library; the entry
points are imported when an env, a scene or a motion script is needed (as Gymnasium does with
its ``entry_point`` strings).

Adding a task: a new folder with its ``TASKS``, and its package name in :data:`TASK_PACKAGES`.
A package outside this repository can be added at run time with :func:`register_task_package`.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from envs.errors import EnvError

TASK_PACKAGES: list[str] = ["envs.tictactoe", "envs.toolbox", "envs.kitchen"]
"""The task folders, one line each."""

NAMESPACE = "MPGrammar"
SYMBOLIC_SUFFIX = "Symbolic"
"""Inserted before the version of a task's env ID to name its physics-free twin."""
EPISODE_END_WRAPPER = "envs.episode_end:EnvEpisodeEnd"
"""The wrapper ``gym.make`` adds last to every task env (``EnvSpec.additional_wrappers``)."""


@dataclass(frozen=True, slots=True)
class ComparisonDemonstrations:
    """The demonstrations ``compare`` gives the demonstration-based agents, and their cost.

    Attributes:
        sequences: the primitive sequences the agents learn from (a recorded episode may be
            cut into several, one per subtask).
        episodes: the demonstrated episodes they come from (the teacher's count).
        physics_steps: ``mj_step`` calls spent recording those episodes (discarded attempts
            included), or None when not known.
        from_library: the episodes are among those the shipped library was learned from (their
            physics is then part of the library's recording, not added to it).
    """

    sequences: tuple[tuple[str, ...], ...]
    episodes: int
    physics_steps: int | None
    from_library: bool = False


PHYSICS_STEPS_COMMENT = re.compile(r"#\s*physics_steps\s+(\d+)\s*$")
"""A DEMOS line's trailing comment giving the ``mj_step`` calls its recording spent."""


def format_recorded_demos(
    sequences: Sequence[Sequence[str]], physics_steps: Sequence[int], comment: str
) -> str:
    """A DEMOS text (``grammar.demos``) of recorded demonstrations, each line ending in
    ``# physics_steps N`` (what recording it cost), after a ``# comment`` line."""
    if len(sequences) != len(physics_steps):
        raise EnvError(f"{len(sequences)} sequences but {len(physics_steps)} physics-step counts")
    lines = [f"# {comment}"] + [
        f"{' '.join(seq)}  # physics_steps {int(steps)}"
        for seq, steps in zip(sequences, physics_steps, strict=True)
    ]
    return "\n".join(lines) + "\n"


def read_recorded_demos(path: str | Path) -> ComparisonDemonstrations:
    """A shipped pool of recorded demonstrations (:func:`format_recorded_demos`) as
    ``compare``'s demonstrations: one episode per line, the physics steps the sum of the lines'
    ``# physics_steps N`` comments (None if a line has none); not from the library.

    Raises:
        EnvError: the file is missing, unreadable or holds no demonstration.
    """
    from grammar.demos import parse_numbered_demos
    from grammar.errors import GrammarError
    from grammar.files import read_text_file

    try:
        text = read_text_file(path, "demonstrations")
        numbered = parse_numbered_demos(text, str(path))
    except GrammarError as error:
        raise EnvError(str(error)) from None
    lines = text.splitlines()
    steps = [PHYSICS_STEPS_COMMENT.search(lines[number - 1]) for number, _ in numbered]
    known = all(match is not None for match in steps)
    physics_steps = sum(int(m.group(1)) for m in steps if m is not None) if known else None
    sequences = tuple(demo for _, demo in numbered)
    return ComparisonDemonstrations(sequences, len(sequences), physics_steps, False)


@dataclass(frozen=True, slots=True)
class PaperSettings:
    """The paper's grammar-induction settings of a task (Section V), as plain data.

    ``agents.induction.paper_experiment`` turns them into ``grammar.reproduce.Experiment``
    (with the package's temperature schedule and chunk domains); ``mpgrammar reproduce`` offers
    every task that has them.

    Attributes:
        demos_file: the paper's demonstrations, a DEMOS file in the task's ``data/``.
        reference_file: the paper's best grammar (grammar text format) in the task's ``data/``.
        eta_rules: eta_calR, the Grammar Poisson prior's (eqs. 7-9) mean number of rules.
        eta_productions: eta_R, its mean number of productions per rule.
        eta_length: eta_r, its mean number of symbols per production.
        operator_weights: eta_op, the proposal weight of each operator (``merge``, ``split``,
            ``chunk``, ``insert``).
        paper_accepted: the number of grammars the paper's chain accepted.
        iterations: the paper's chain length.
    """

    demos_file: str
    reference_file: str
    eta_rules: float
    eta_productions: float
    eta_length: float
    operator_weights: Mapping[str, float]
    paper_accepted: int
    iterations: int = 400


@dataclass(frozen=True, slots=True)
class TaskSpec:
    """One registered task version: what the rest of the project needs to know of it.

    Attributes:
        name: the task's name on the command line and in tables (``tictactoe``).
        env_id: the Gymnasium ID (``MPGrammar/TicTacToeTurn-v0``).
        env_entry_point: ``module:Class`` of the env.
        folder: the task's folder (its ``data/`` holds the shipped library).
        max_episode_steps: the episode limit in primitives, registered with Gymnasium for the
            env and its twin (``gym.spec(env_id).max_episode_steps``, as Gymnasium's own envs
            do): the env's own default ``max_primitives``, at which it truncates itself.
        scene_entry_point: ``module:Class`` of the task's MuJoCo scene (recording, rendering),
            or ``""`` for a task without a scene of ours.
        demonstrations: the primitive sequences the scripted demonstrator executes, cycled in
            this order (``envs.recording``), for a task whose situations admit them all.
        demonstration_chooser: ``module:function`` of ``(scene, rng) -> sequence``, for a task
            whose situations decide what can be demonstrated: called after each reset, it picks
            one of the sequences valid in that situation (``""``: cycle ``demonstrations``).
        language_entry_point: ``module:function`` of ``() -> tuple of sequences``: every
            primitive sequence that succeeds from at least one situation the task can reset to
            (the task's rule, without wasted primitives); ``""``: the ``demonstrations``.
        recorder: ``module:function`` with the signature of ``envs.recording.record_and_learn``
            (``task, n_demos, seed, out_dir, progress -> DemosOutput``), for a task recorded by
            its own demonstrator (``""``: ``envs.recording.record_and_learn``).
        n_demos: the default number of demonstrations (the paper's count where it has one).
        paper: the paper's grammar-induction settings of the task, or None (a task the paper
            did not run).
        env_kwargs: default keyword arguments of ``gym.make``.
        library_file: the shipped library's file name in ``folder/data`` (several versions of
            a task may ship different libraries).
        comparison_demonstrations: ``module:function`` of ``() -> ComparisonDemonstrations``,
            for a task that ships a pool of demonstrations recorded for the studies' agents to
            learn from (``""``: the first ``n_demos`` of the library's own recording, see
            :meth:`compared_demonstrations`).
        induction_settings: the task whose paper settings the grammar induction uses
            (``agents.induction.paper_settings``; ``""``: this task's own).
        twin_entry_point: ``module:Class`` of the task's physics-free twin
            (``envs.symbolic.SymbolicEnv``), registered as :attr:`twin_env_id` with the
            ``env_kwargs`` it accepts; ``""``: no twin.
        twin_kwargs: default keyword arguments of the twin's ``gym.make``.

    Raises:
        EnvError: a task with a twin whose ``env_id`` has no ``-v<N>`` version.
    """

    name: str
    env_id: str
    env_entry_point: str
    folder: Path
    max_episode_steps: int
    scene_entry_point: str = ""
    demonstrations: tuple[tuple[str, ...], ...] = ()
    demonstration_chooser: str = ""
    language_entry_point: str = ""
    recorder: str = ""
    n_demos: int = 1
    paper: PaperSettings | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    library_file: str = "library.npz"
    comparison_demonstrations: str = ""
    induction_settings: str = ""
    twin_entry_point: str = ""
    twin_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.twin_entry_point:
            self.twin_env_id  # noqa: B018 - raises for an env ID without a version

    @property
    def twin_env_id(self) -> str:
        """The Gymnasium ID of the task's physics-free twin, its env ID with
        :data:`SYMBOLIC_SUFFIX` before the version (``MPGrammar/TicTacToeTurn-v0`` ->
        ``MPGrammar/TicTacToeTurnSymbolic-v0``); ``""`` for a task without a twin.

        Raises:
            EnvError: the env ID has no ``-v<N>`` version.
        """
        if not self.twin_entry_point:
            return ""
        name, dash, version = self.env_id.rpartition("-v")
        if not dash or not name or not version.isdigit():
            raise EnvError(f"task {self.name!r}: env ID {self.env_id!r} has no -v<N> version")
        return f"{name}{SYMBOLIC_SUFFIX}-v{version}"

    @property
    def library_path(self) -> Path:
        """The shipped primitive library of the task."""
        return self.folder / "data" / self.library_file

    @property
    def language(self) -> tuple[tuple[str, ...], ...]:
        """The task's valid primitive sequences (see ``language_entry_point``)."""
        if not self.language_entry_point:
            return self.demonstrations
        return tuple(tuple(s) for s in load_entry_point(self.language_entry_point)())

    def demonstration_sequences(self, n_demos: int) -> list[tuple[str, ...]]:
        """The labelled sequences of ``n_demos`` scripted demonstrations, in recording order,
        for a task without a ``demonstration_chooser``.

        The demonstrator cycles through :attr:`demonstrations`, so 16 tic-tac-toe
        demonstrations hold each turn 4 times and 3 toolbox ones each order once.

        Raises:
            EnvError: the task chooses its demonstrations per situation.
        """
        if self.demonstration_chooser or not self.demonstrations:
            raise EnvError(f"task {self.name!r} chooses its demonstrations per situation")
        return [self.demonstrations[i % len(self.demonstrations)] for i in range(n_demos)]

    def library_recording(self) -> tuple[int | None, int | None]:
        """(demonstrations, physics steps) spent recording the shipped library, from its
        ``recording`` metadata (``PrimitiveLibrary.recording``); None where not recorded."""
        from primitives.library import PrimitiveLibrary

        recording = PrimitiveLibrary.load(self.library_path).recording
        return recording.get("demonstrations"), recording.get("physics_steps")

    def compared_demonstrations(self) -> ComparisonDemonstrations:
        """The demonstrations ``compare`` gives this task's demonstration-based agents.

        The task's ``comparison_demonstrations`` if it has one; else the labels of the first
        ``n_demos`` demonstrations of the shipped library's recording (the recorder cycles
        :attr:`demonstrations` in order, so these are :meth:`demonstration_sequences`), with
        the physics steps the recording spent on them. Their cost is then part of the
        library's: the agents learn from recordings the library was learned from too.
        """
        if self.comparison_demonstrations:
            made = load_entry_point(self.comparison_demonstrations)()
            if not isinstance(made, ComparisonDemonstrations):
                raise EnvError(f"{self.comparison_demonstrations} returned {type(made).__name__}")
            return made
        from primitives.library import PrimitiveLibrary

        sequences = tuple(self.demonstration_sequences(self.n_demos))
        recording = PrimitiveLibrary.load(self.library_path).recording
        recorded = [tuple(s) for s in recording.get("sequences", ())]
        per_demo = recording.get("physics_steps_per_demonstration", ())
        physics_steps = None
        if tuple(recorded[: len(sequences)]) == sequences and len(per_demo) >= len(sequences):
            physics_steps = int(sum(per_demo[: len(sequences)]))
        return ComparisonDemonstrations(sequences, len(sequences), physics_steps, True)

    @property
    def recordable(self) -> bool:
        """``mpgrammar demos`` can record it (it has a scene of ours or its own recorder)."""
        return bool(self.scene_entry_point or self.recorder)

    def record_and_learn(self, *args: Any, **kwargs: Any) -> Any:
        """Record demonstrations and learn the library: the task's ``recorder``, else
        ``envs.recording.record_and_learn`` (same arguments after the task's name)."""
        recorder = load_entry_point(self.recorder or "envs.recording:record_and_learn")
        return recorder(self.name, *args, **kwargs)


_TASKS: dict[str, TaskSpec] = {}


def _load_package(package: str) -> tuple[TaskSpec, ...]:
    try:
        module = importlib.import_module(package)
    except ImportError as error:
        raise EnvError(f"task package {package!r} cannot be imported ({error})") from None
    specs = getattr(module, "TASKS", None)
    if not isinstance(specs, tuple) or not all(isinstance(s, TaskSpec) for s in specs):
        raise EnvError(f"task package {package!r} defines no TASKS tuple of TaskSpec")
    return specs


def _add(specs: Sequence[TaskSpec]) -> None:
    for spec in specs:
        known = _TASKS.get(spec.name)
        if known is not None and known != spec:
            raise EnvError(f"two tasks are named {spec.name!r}")
        _TASKS[spec.name] = spec


def tasks() -> Mapping[str, TaskSpec]:
    """Every registered task version by name, in registration order."""
    if not _TASKS:
        for package in TASK_PACKAGES:
            _add(_load_package(package))
    return MappingProxyType(_TASKS)


def task_names() -> tuple[str, ...]:
    """The names of the registered tasks (the CLI's choices)."""
    return tuple(tasks())


def paper_task_names() -> tuple[str, ...]:
    """The names of the tasks with the paper's settings (``reproduce``'s choices)."""
    return tuple(name for name, task in tasks().items() if task.paper is not None)


def get_task(name: str) -> TaskSpec:
    """The task called ``name``.

    Raises:
        EnvError: no task of that name.
    """
    try:
        return tasks()[name]
    except KeyError:
        raise EnvError(f"unknown task {name!r} (choose from {', '.join(tasks())})") from None


def task_for_env(env_id: str) -> TaskSpec | None:
    """The task whose env (or physics-free twin) is ``env_id`` (an ``envs:`` prefix allowed),
    or None."""
    bare = env_id.split(":", 1)[-1]
    return next((t for t in tasks().values() if bare in (t.env_id, t.twin_env_id)), None)


def register_envs(specs: Sequence[TaskSpec] | None = None) -> None:
    """Register the envs of ``specs`` (default: every task) with Gymnasium, once each, and
    beside each env its physics-free twin (:attr:`TaskSpec.twin_env_id`) where it has one.

    Each carries the task's ``max_episode_steps``, so ``gym.make`` adds Gymnasium's
    ``TimeLimit`` at the step where the env truncates itself, and then
    :class:`envs.episode_end.EnvEpisodeEnd`, which keeps the episode's end the env's own
    (a step that terminates is not also truncated; no limit below the env's own).
    """
    import warnings

    import gymnasium as gym
    from gymnasium.envs.registration import WrapperSpec

    # Gymnasium warns that a -v0 is "out of date" once a -v1 of the same name exists; here the
    # versions are different tasks (the v0s reproduce the paper) and none is deprecated.
    warnings.filterwarnings(
        "ignore", message=rf".*{NAMESPACE}/\w+-v\d+ is out of date", category=DeprecationWarning
    )
    for spec in tasks().values() if specs is None else specs:
        entries = [(spec.env_id, spec.env_entry_point, spec.env_kwargs)]
        if spec.twin_entry_point:
            entries.append((spec.twin_env_id, spec.twin_entry_point, spec.twin_kwargs))
        for env_id, entry_point, kwargs in entries:
            if env_id not in gym.registry:
                gym.register(
                    id=env_id,
                    entry_point=entry_point,
                    max_episode_steps=spec.max_episode_steps,
                    additional_wrappers=(WrapperSpec("EnvEpisodeEnd", EPISODE_END_WRAPPER, {}),),
                    kwargs=dict(kwargs),
                )


def register_task_package(package: str) -> tuple[TaskSpec, ...]:
    """Add the tasks of an importable package (a folder with ``TASKS``) and register their envs.

    Returns:
        The package's task specs.

    Raises:
        EnvError: the package cannot be imported, has no ``TASKS``, or reuses a task name.
    """
    specs = _load_package(package)
    tasks()
    _add(specs)
    if package not in TASK_PACKAGES:
        TASK_PACKAGES.append(package)
    register_envs(specs)
    return specs


def load_entry_point(entry_point: str) -> Callable[..., Any]:
    """The object that a ``module:name`` string names.

    Raises:
        EnvError: malformed string, or the module or name does not exist.
    """
    module_name, _, attribute = entry_point.partition(":")
    if not module_name or not attribute:
        raise EnvError(f"entry point {entry_point!r} is not 'module:name'")
    try:
        return getattr(importlib.import_module(module_name), attribute)
    except (ImportError, AttributeError) as error:
        raise EnvError(f"entry point {entry_point!r} cannot be loaded ({error})") from None


def make_scene(task: str, **kwargs: Any) -> Any:
    """A fresh scene object of ``task`` (``envs.scenes.Scene``), e.g. for recording.

    Raises:
        EnvError: unknown task, or a task without a scene of ours.
    """
    spec = get_task(task)
    if not spec.scene_entry_point:
        raise EnvError(f"task {task!r} has no scene of its own")
    return load_entry_point(spec.scene_entry_point)(**kwargs)


def make_env(env_id: str, **kwargs: Any) -> Any:
    """``gym.make(env_id, **kwargs)``, with Gymnasium's errors for an unknown or malformed ID
    (or bad keyword arguments) turned into :class:`EnvError`.

    Raises:
        EnvError: no such env, or it rejects the arguments.
    """
    import gymnasium as gym

    try:
        return gym.make(env_id, **kwargs)
    except gym.error.Error as error:
        raise EnvError(f"env {env_id!r}: {error}") from None
    except TypeError as error:
        raise EnvError(f"env {env_id!r} rejects the arguments {sorted(kwargs)}: {error}") from None
