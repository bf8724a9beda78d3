"""The synthetic task languages (experiments/benchmarks/languages) and their loader: every file
reads, is finite and within the suite's bounds, its probabilities are the PCFG's (Earley's
inside probabilities) and sum to 1; the README names the families the files have; the
demonstration pool is reproducible, nested and drawn from the PCFG."""

from __future__ import annotations

import itertools
import math
import re
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest

from experiments.benchmarks import language_suite
from experiments.benchmarks.language_suite import (
    FAMILIES,
    LANGUAGES_DIR,
    MAX_LENGTH,
    MAX_SENTENCES,
    MIN_LENGTH,
    MIN_SENTENCES,
    PARTS,
    demonstration_pool,
    load_suite,
    memoriser_recall,
    read_task,
)
from grammar.earley import EarleyParser
from grammar.errors import GrammarError

#: The families issue 21 asks the suite for, in each part.
ISSUE_FAMILIES = ("any-order", "product", "optional", "repetition", "nested", "dyck")
#: The families where over-generalising is tempting.
TEMPTING_FAMILIES = ("agreement", "mixture", "fixed-count")
README = LANGUAGES_DIR / "README.md"
SUITE_FILES = [path for part in PARTS for path in sorted((LANGUAGES_DIR / part).glob("*.pcfg"))]


@pytest.fixture(scope="module")
def suite() -> dict[str, tuple[language_suite.SuiteTask, ...]]:
    return {part: load_suite(part) for part in PARTS}


@pytest.mark.parametrize("path", SUITE_FILES, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_suite_file_is_a_finite_language_within_bounds(path: Path) -> None:
    task = read_task(path, path.parent.name)
    assert task.name == path.stem and task.family in FAMILIES
    assert MIN_SENTENCES <= len(task.distribution) <= MAX_SENTENCES
    assert all(MIN_LENGTH <= len(s) <= MAX_LENGTH for s in task.language)
    assert math.fsum(task.distribution.values()) == pytest.approx(1.0, abs=1e-9)
    assert len(set(task.distribution.values())) > 1, "a demonstrator with habits, not uniform"
    assert all(t == t.lower() for t in task.grammar.terminals)
    assert all(n == n.upper() for n in task.grammar.nonterminals)
    parser = EarleyParser(task.grammar)
    for sentence, prob in task.distribution.items():
        assert math.exp(parser.parse(sentence).log_inside) == pytest.approx(prob, rel=1e-9)


# -- the design languages as their stories tell them, enumerated without the grammars ----------
# (the held-out languages get no such test here: it would describe them to the lead)

Sentence = tuple[str, ...]


def _handle(item: str, place: str) -> Sentence:
    return (f"pick_{item}", "close", place, "open")


def _kitchen_precedence() -> Iterator[Sentence]:
    verbs = {"microwave": "pull_microwave", "kettle": "carry_kettle", "slide": "push_slide"}
    verbs |= {"top_knob": "turn_top_knob", "hinge": "pull_hinge"}
    for order in itertools.permutations(verbs):
        if order.index("hinge") > max(order.index("slide"), order.index("top_knob")):
            yield tuple(
                p for s in order for p in (f"reach_{s}", "close", verbs[s], "open", f"retreat_{s}")
            )


def _lunch_tray() -> Iterator[Sentence]:
    slots = [("sandwich", "salad", "soup"), ("water", "juice", "milk", "tea")]
    slots += [("apple", "yogurt", "cookie"), ("fork", "spoon", "chopsticks")]
    for items in itertools.product(*slots):
        yield sum((_handle(item, "place_tray") for item in items), ()) + ("push_tray", "home")


def _workpiece_prep() -> Iterator[Sentence]:
    for blow, measure, deburr, oil, inspect in itertools.product((False, True), repeat=5):
        yield (
            _handle("part", "place_vise")
            + ("pick_airgun", "close", "blow_chips", "place_airgun", "open") * blow
            + ("reach_gauge", "measure_part", "retreat_gauge") * measure
            + ("pick_drill", "close", "drill_hole")
            + ("deburr_hole",) * deburr
            + ("place_drill", "open")
            + ("pick_oiler", "close", "oil_part", "place_oiler", "open") * oil
            + ("reach_camera", "inspect_part", "retreat_camera") * inspect
            + ("home",)
        )


def _shelf_screws() -> Iterator[Sentence]:
    for screws in range(1, 5):
        for bins in itertools.product(("box", "tray"), repeat=screws):
            for checks in (1, 2):
                yield (
                    _handle("shelf", "place_shelf")
                    + sum((_handle(f"screw_{b}", "drive_screw") for b in bins), ())
                    + ("pick_level", "close", "check_level", "place_level", "open") * checks
                    + ("home",)
                )


def _coffee_nested() -> Iterator[Sentence]:
    brews: list[Sentence] = []
    for grind, tamps in itertools.product(("grind_single", "grind_double"), (1, 2)):
        brews.append(("pick_portafilter", "close", grind) + ("tamp",) * tamps)
        brews[-1] += ("lock_portafilter", "open", "press_brew")
    for pod in ("dark", "mild", "decaf"):
        brews.append((f"pick_pod_{pod}", "close", "insert_pod", "open", "press_brew"))
    for scoops in (1, 2, 3):
        brews.append(_handle("filter", "place_filter") + ("scoop",) * scoops)
        brews[-1] += ("pour_water", "press_brew")
    additions: list[Sentence] = [()]
    additions += [
        ("pick_jug", "close", f, "pour_milk", "place_jug", "open")
        for f in ("froth_short", "froth_long")
    ]
    additions += [
        ("pick_spoon", "close", "scoop_sugar") + ("stir",) * n + ("place_spoon", "open")
        for n in (1, 2)
    ]
    for cup, brew, addition, place in itertools.product(
        ("cup", "mug"), brews, additions, ("place_table", "place_tray")
    ):
        yield (
            _handle(cup, "place_machine") + brew + addition + _handle("machine", place) + ("home",)
        )


def _fixture_ballot() -> Iterator[Sentence]:
    for kinds in itertools.product(("board", "screw"), repeat=10):
        leads = list(itertools.accumulate(1 if k == "board" else -1 for k in kinds))
        if leads[-1] == 0 and min(leads) >= 0 and max(leads) <= 3:
            yield tuple(p for k in kinds for p in (f"take_{k}", "close", "give", "open"))


def _dish_agreement() -> Iterator[Sentence]:
    for dish, scrub, rinses, dry in itertools.product(
        ("cup", "plate", "bowl", "pan", "pot"), (False, True), (1, 2, 3), (False, True)
    ):
        middle = ("carry_sink",) + ("scrub",) * scrub + ("rinse",) * rinses + ("dry",) * dry
        yield (
            (f"pick_{dish}", "close")
            + middle
            + ("carry_rack", f"place_{dish}_rack", "open", "home")
        )


def _wipe_or_dry() -> Iterator[Sentence]:
    places = ("wipe_left", "wipe_center", "wipe_right")
    for n in (2, 3):
        for strokes in itertools.product(places, repeat=n):
            yield (
                "pick_sponge",
                "close",
                "wet_sponge",
                *strokes,
                "rinse_sponge",
                "place_sponge",
                "open",
                "home",
            )
    for n, fold in itertools.product((1, 2), (False, True)):
        for strokes in itertools.product(places, repeat=n):
            yield (
                ("pick_towel", "close", *strokes)
                + ("fold_towel",) * fold
                + ("place_towel", "open", "home")
            )


DESIGN_LANGUAGES = {
    "kitchen_precedence": _kitchen_precedence,
    "lunch_tray": _lunch_tray,
    "workpiece_prep": _workpiece_prep,
    "shelf_screws": _shelf_screws,
    "coffee_nested": _coffee_nested,
    "fixture_ballot": _fixture_ballot,
    "dish_agreement": _dish_agreement,
    "wipe_or_dry": _wipe_or_dry,
}


def test_every_design_language_is_the_language_its_story_tells(suite) -> None:
    assert {task.name for task in suite["design"]} == set(DESIGN_LANGUAGES)
    for task in suite["design"]:
        expected = list(DESIGN_LANGUAGES[task.name]())
        assert len(expected) == len(set(expected)), task.name
        assert set(task.language) == set(expected), task.name


def test_each_part_has_eight_languages_covering_the_issue_families(suite) -> None:
    for part in PARTS:
        families = {task.family for task in suite[part]}
        assert len(suite[part]) == 8, part
        assert set(ISSUE_FAMILIES) <= families, part
    assert len(set(TEMPTING_FAMILIES) & {task.family for task in suite["heldout"]}) >= 2
    design = {task.name for task in suite["design"]}
    assert not design & {task.name for task in suite["heldout"]}


def _section(text: str, title: str) -> str:
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, re.MULTILINE | re.DOTALL)
    assert match, title
    return match.group(1)


def _table(section: str) -> list[list[str]]:
    rows = [line.strip("|").split("|") for line in section.splitlines() if line.startswith("| ")]
    return [[cell.strip() for cell in row] for row in rows[1:]]  # without the head row


def test_the_readme_names_the_families_and_the_design_tasks_the_files_have(suite) -> None:
    text = README.read_text(encoding="utf-8")
    families = {row[0]: row[1] for row in _table(_section(text, "Families"))}
    assert families == dict(FAMILIES)
    design = {row[0]: row[1] for row in _table(_section(text, "Design part"))}
    assert design == {task.name: task.family for task in suite["design"]}
    heldout = _section(text, "Held-out part")
    named = {family for family in FAMILIES if re.search(rf"\b{re.escape(family)}\b", heldout)}
    assert named == {task.family for task in suite["heldout"]}
    assert f"{len(suite['heldout'])} languages" in heldout
    # held-out names say nothing of the task (listings and test ids show them)
    assert all(re.fullmatch(r"heldout_\d\d", task.name) for task in suite["heldout"])


def test_the_pool_is_reproducible_nested_and_inside_the_language(suite) -> None:
    for task in suite["design"]:
        pool = demonstration_pool(task, 16, seed=3)
        assert pool == demonstration_pool(task, 16, seed=3)
        assert pool[:4] == demonstration_pool(task, 4, seed=3)
        assert pool != demonstration_pool(task, 16, seed=4)
        assert set(pool) <= set(task.distribution)


def test_the_pool_follows_the_pcfg_distribution(suite) -> None:
    """Total variation between 20,000 draws (seed 0) and the exact distribution, tolerance
    0.05 (its expectation is about 0.02 for these 60 sentences; a uniform draw over the
    language is 0.37 away)."""
    task = next(t for t in suite["design"] if t.name == "shelf_screws")
    draws = Counter(demonstration_pool(task, 20_000, seed=0))
    distance = 0.5 * sum(abs(draws[s] / 20_000 - p) for s, p in task.distribution.items())
    uniform = 0.5 * sum(abs(1 / len(task.distribution) - p) for p in task.distribution.values())
    assert distance < 0.05 < uniform


def test_memoriser_recall_is_the_share_of_distinct_demonstrations(suite) -> None:
    task = suite["design"][0]
    recall = memoriser_recall(task, (1, 4, 8), seeds=(0, 1, 2))
    expected = {
        k: sum(len(set(demonstration_pool(task, k, seed))) for seed in (0, 1, 2))
        / (3 * len(task.distribution))
        for k in (1, 4, 8)
    }
    assert recall == pytest.approx(expected, rel=1e-12)
    assert recall[1] == pytest.approx(1 / len(task.distribution))


def test_the_table_prints_one_row_per_design_task(capsys) -> None:
    language_suite.main(["--counts", "4,8", "--seeds", "2"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("| task | family | sentences | lengths | replay recall k=4 |")
    assert sorted(line.split(" | ")[0][2:] for line in lines[2:]) == sorted(
        path.stem for path in (LANGUAGES_DIR / "design").glob("*.pcfg")
    )


HEADER = """# name: {name}
# family: {family}
# story: A robot
#   does something.
# generalise: Everything.
"""
TWENTY = "START -> X Y [1.0]\nX -> " + " | ".join(f"pick_{i} close" for i in range(5)) + "\n"
TWENTY += "Y -> " + " | ".join(f"place_{i} open" for i in range(4)) + "\n"
#: 20 sentences of 2 primitives, and 20 of 41 (4 + 37)
SHORT = TWENTY.replace(" close", "").replace(" open", "")
LONG = TWENTY.replace("X Y", "X Y " + " ".join(["home"] * 37))


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.pcfg"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_well_formed_file_reads_with_its_header(tmp_path: Path) -> None:
    path = _write(tmp_path, "tiny", HEADER.format(name="tiny", family="product") + TWENTY)
    task = read_task(path, "design")
    assert (task.name, task.family, task.part) == ("tiny", "product", "design")
    assert task.story == "A robot does something." and task.generalise == "Everything."
    assert len(task.language) == 20 and task.language == tuple(sorted(task.language))


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("tiny", HEADER.format(name="other", family="product") + TWENTY, "not the file's stem"),
        ("tiny", HEADER.format(name="tiny", family="soup") + TWENTY, "unknown family 'soup'"),
        ("tiny", "# name: tiny\n# family: product\n" + TWENTY, "'story' is missing"),
        ("tiny", "# name: tiny\n# story\n" + TWENTY, r"tiny.pcfg:2: expected a header field"),
        ("tiny", HEADER.format(name="tiny", family="product") + "# name: x\n" + TWENTY, "twice"),
        (
            "tiny",
            HEADER.format(name="tiny", family="product") + "START -> a b c [0.5] | d e f [0.5]\n",
            "2 sentences, fewer than 20",
        ),
        ("tiny", HEADER.format(name="tiny", family="product") + SHORT, "2 primitives, outside"),
        ("tiny", HEADER.format(name="tiny", family="product") + LONG, "41 primitives, outside"),
        (
            "tiny",
            HEADER.format(name="tiny", family="product") + "START -> a START [0.5] | a b c [0.5]\n",
            "tiny.pcfg: the language is infinite",
        ),
    ],
)
def test_a_file_outside_the_suite_rules_is_refused_naming_it(
    tmp_path: Path, name: str, text: str, message: str
) -> None:
    path = _write(tmp_path, name, text)
    with pytest.raises(GrammarError, match=message):
        read_task(path, "design")


def test_an_unknown_part_or_an_empty_part_is_refused(tmp_path: Path) -> None:
    with pytest.raises(GrammarError, match="unknown suite part 'test'"):
        load_suite("test")
    (tmp_path / "design").mkdir()
    with pytest.raises(GrammarError, match="no task languages"):
        load_suite("design", root=tmp_path)
