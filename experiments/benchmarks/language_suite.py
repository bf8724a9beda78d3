"""The synthetic task languages of the generalisation benchmark (issue 21, item 4).

Each task is one PCFG file under ``languages/<part>/<name>.pcfg`` (see ``languages/README.md``):
its support is the task's valid language (finite), its probabilities the distribution the
demonstrations are drawn from. The file opens with a header of comment lines::

    # name: lunch_tray
    # family: product
    # story: The robot assembles a lunch tray ...
    #   (a line indented after '#' continues the field above)
    # generalise: Four independent slots ...

The suite has two parts. ``design``: the languages a learner may be designed and tuned on.
``heldout``: scored only in the final evaluation and reported separately; nobody designing the
learner reads those files.

:func:`load_suite` reads one part and checks every task against the suite's bounds;
:func:`demonstration_pool` draws a seed's demonstrations (the first ``k`` of one seed's pool
are the draws of ``k``, nested as ``agents.generalization.draw_demonstrations`` nests the real
tasks'); :func:`memoriser_recall` is the recall of replaying the distinct demonstrations, the
baseline a generalising learner must beat. ``python -m experiments.benchmarks.language_suite``
prints the design part's table (``--part heldout`` only for the final evaluation).
"""

from __future__ import annotations

import argparse
import re
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from grammar.errors import GrammarError
from grammar.files import read_text_file
from grammar.language import Sentence, finite_language
from grammar.model import Grammar
from grammar.sampling import sample_many
from grammar.text import parse_grammar

LANGUAGES_DIR = Path(__file__).resolve().parent / "languages"
PARTS = ("design", "heldout")

FAMILIES: Mapping[str, str] = MappingProxyType(
    {
        "any-order": "sub-routines in any order, possibly under precedence constraints",
        "product": "independent choices in fixed slots",
        "optional": "optional steps, each in its fixed place",
        "repetition": "steps repeated a bounded number of times",
        "nested": "sub-routines with choices at several levels",
        "dyck": "a bounded Dyck / ballot language (matched pairs, bounded depth or lead)",
        "agreement": "a dependence across a shared middle (the object picked is the one placed)",
        "mixture": "two routines that share primitives",
        "fixed-count": "exactly n of each kind, in any interleaving",
    }
)
"""The suite's families of task languages and what each one is."""

#: Bounds every task language keeps: its number of sentences and their lengths.
MIN_SENTENCES, MAX_SENTENCES = 20, 2000
MIN_LENGTH, MAX_LENGTH = 3, 40

HEADER_FIELDS = ("name", "family", "story", "generalise")
_FIELD = re.compile(r"^# (" + "|".join(HEADER_FIELDS) + r"): ?(.*)$")


@dataclass(frozen=True, slots=True)
class SuiteTask:
    """One task language of the suite.

    Args:
        name: the task's name (its file's stem).
        family: one of :data:`FAMILIES`.
        part: ``"design"`` or ``"heldout"``.
        story: what robot task the language models.
        generalise: what a learner should generalise, and which over-generalisation is wrong.
        grammar: the task's PCFG.
        distribution: every valid sentence -> its probability under the PCFG (they sum to 1).
    """

    name: str
    family: str
    part: str
    story: str
    generalise: str
    grammar: Grammar
    distribution: Mapping[Sentence, float]

    @property
    def language(self) -> tuple[Sentence, ...]:
        """The valid sentences (the PCFG's support), sorted."""
        return tuple(sorted(self.distribution))


def parse_header(text: str, source: str) -> dict[str, str]:
    """The header fields of a suite file (:data:`HEADER_FIELDS`, each exactly once).

    Raises:
        GrammarError: ``source:line:`` a comment line of the header that is neither a field nor
            a continuation, a field given twice, or ``source:`` a missing field.
    """
    fields: dict[str, str] = {}
    current: str | None = None
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.startswith("#"):
            break
        match = _FIELD.match(line)
        if match:
            current = match.group(1)
            if current in fields:
                raise GrammarError(f"{source}:{number}: header field {current!r} given twice")
            fields[current] = match.group(2).strip()
        elif current is not None and line.startswith("#  ") and line[1:].strip():
            fields[current] = f"{fields[current]} {line[1:].strip()}".strip()
        else:
            raise GrammarError(
                f"{source}:{number}: expected a header field ('# name: ...', one of "
                f"{', '.join(HEADER_FIELDS)}) or its indented continuation, got {line!r}"
            )
    for key in HEADER_FIELDS:
        if not fields.get(key):
            raise GrammarError(f"{source}: header field {key!r} is missing or empty")
    return fields


def read_task(path: str | Path, part: str) -> SuiteTask:
    """Read one suite file and check it against the suite's bounds.

    Raises:
        GrammarError: the file is unreadable, its header or grammar is malformed, its name is
            not its file's stem, its family is unknown, or its language is infinite, has fewer
            than :data:`MIN_SENTENCES` or more than :data:`MAX_SENTENCES` sentences, or a
            sentence shorter than :data:`MIN_LENGTH` or longer than :data:`MAX_LENGTH`.
    """
    path = Path(path)
    text = read_text_file(path, "grammar")
    fields = parse_header(text, str(path))
    if fields["name"] != path.stem:
        raise GrammarError(f"{path}: header name {fields['name']!r} is not the file's stem")
    if fields["family"] not in FAMILIES:
        raise GrammarError(
            f"{path}: unknown family {fields['family']!r} (one of {', '.join(FAMILIES)})"
        )
    grammar = parse_grammar(text, str(path))
    try:
        distribution = finite_language(grammar, max_sentences=MAX_SENTENCES)
    except GrammarError as error:
        raise GrammarError(f"{path}: {error}", rule=error.rule) from None
    if len(distribution) < MIN_SENTENCES:
        raise GrammarError(
            f"{path}: the language has {len(distribution)} sentences, fewer than {MIN_SENTENCES}"
        )
    for sentence in distribution:
        if not MIN_LENGTH <= len(sentence) <= MAX_LENGTH:
            raise GrammarError(
                f"{path}: sentence {' '.join(sentence)!r} has {len(sentence)} primitives, "
                f"outside [{MIN_LENGTH}, {MAX_LENGTH}]"
            )
    return SuiteTask(
        name=fields["name"],
        family=fields["family"],
        part=part,
        story=fields["story"],
        generalise=fields["generalise"],
        grammar=grammar,
        distribution=MappingProxyType(distribution),
    )


def load_suite(part: str, root: str | Path = LANGUAGES_DIR) -> tuple[SuiteTask, ...]:
    """Every task of one part of the suite, sorted by name.

    Args:
        part: ``"design"`` (for design decisions) or ``"heldout"`` (the final evaluation only).
        root: the folder holding the parts' folders (the shipped suite by default).

    Raises:
        GrammarError: an unknown part, a part without files, or a file :func:`read_task`
            refuses.
    """
    if part not in PARTS:
        raise GrammarError(f"unknown suite part {part!r} (one of {', '.join(PARTS)})")
    paths = sorted((Path(root) / part).glob("*.pcfg"))
    if not paths:
        raise GrammarError(f"{Path(root) / part}: no task languages (*.pcfg)")
    return tuple(read_task(path, part) for path in paths)


def demonstration_pool(task: SuiteTask, size: int, seed: int) -> tuple[Sentence, ...]:
    """``size`` demonstrations drawn i.i.d. from the task's PCFG with the seed's generator.

    The draws are sequential, so the first ``k`` of a seed's pool are its pool of size ``k``:
    a benchmark takes them as the draws of ``k`` demonstrations (nested across ``k``).

    Raises:
        GrammarError: ``size`` < 1.
    """
    if size < 1:
        raise GrammarError(f"a demonstration pool needs size >= 1, got {size}")
    draws = sample_many(task.grammar, size, np.random.default_rng(seed))
    return tuple(tuple(draw) for draw in draws)


def memoriser_recall(
    task: SuiteTask, counts: Sequence[int], seeds: Sequence[int]
) -> dict[int, float]:
    """The recall of replaying the demonstrations (distinct demonstrations / |L|) for each
    count ``k``, the mean over ``seeds`` of the first ``k`` of each seed's pool."""
    pools = {seed: demonstration_pool(task, max(counts), seed) for seed in seeds}
    size = len(task.distribution)
    return {k: statistics.fmean(len(set(pools[seed][:k])) / size for seed in seeds) for k in counts}


def format_table(tasks: Sequence[SuiteTask], counts: Sequence[int], seeds: Sequence[int]) -> str:
    """A Markdown table: name, family, number of sentences, their lengths, and the memoriser's
    recall at each count (mean over the seeds)."""
    head = ["task", "family", "sentences", "lengths"] + [f"replay recall k={k}" for k in counts]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for task in tasks:
        lengths = [len(sentence) for sentence in task.distribution]
        recall = memoriser_recall(task, counts, seeds)
        cells = [task.name, task.family, str(len(task.distribution))]
        cells.append(f"{min(lengths)}-{max(lengths)}")
        cells += [f"{recall[k]:.3f}" for k in counts]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="The synthetic task languages of the suite.")
    parser.add_argument("--part", choices=PARTS, default="design")
    parser.add_argument("--counts", default="4,8", help="demonstration counts, comma-separated")
    parser.add_argument("--seeds", type=int, default=10, help="seeds 0 .. n-1")
    args = parser.parse_args(argv)
    counts = [int(k) for k in args.counts.split(",")]
    seeds = list(range(args.seeds))
    print(format_table(load_suite(args.part), counts, seeds), end="")


if __name__ == "__main__":
    main()
