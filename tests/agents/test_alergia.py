"""The ALERGIA agent: automata worked out by hand, a brute-force language oracle, its files."""

from __future__ import annotations

import inspect
import itertools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from agents.alergia import DEFAULT_EPS, AlergiaAgent, build_alergia, learn_automaton
from agents.automaton import ProbabilisticAutomaton, read_automaton
from agents.errors import AgentError
from agents.language import score_model_language
from agents.sequence_policy import SequenceState
from mpgrammar.limits import LimitError

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"
TOOLBOX = "MPGrammarTest/SymbolicToolbox-v0"
NAMES = ("pick_near", "pick_far", "place_left", "place_right", "home", "close", "open")
NEAR_LEFT = ("pick_near", "close", "place_left", "open", "home")
NEAR_RIGHT = ("pick_near", "close", "place_right", "open", "home")
FAR_LEFT = ("pick_far", "close", "place_left", "open", "home")
FAR_RIGHT = ("pick_far", "close", "place_right", "open", "home")
DEMOS = [NEAR_LEFT, NEAR_RIGHT, FAR_LEFT]
REPO = Path(__file__).resolve().parents[2]


def _indices(names):
    return tuple(NAMES.index(n) for n in names)


def _walk(automaton: ProbabilisticAutomaton, sentence) -> float:
    """The oracle's probability of ``sentence``: the automaton's table read directly."""
    state, probability = 0, 1.0
    for symbol in sentence:
        step = {s: (target, p) for s, target, p in automaton.states[state].transitions}
        if symbol not in step:
            return 0.0
        state, p = step[symbol]
        probability *= p
    return probability * automaton.states[state].end


def _brute_force(automaton, alphabet, max_length) -> dict[tuple[str, ...], float]:
    """Every sequence over ``alphabet`` of 1..max_length symbols with positive probability."""
    language = {}
    for length in range(1, max_length + 1):
        for sentence in itertools.product(alphabet, repeat=length):
            probability = _walk(automaton, sentence)
            if probability > 0.0:
                language[sentence] = probability
    return language


def test_the_turns_merge_into_the_chain_worked_out_by_hand():
    # By hand (AALpy's order: prefixes shortest first, then lexicographic): the close after
    # pick_near ({left: 1, right: 1}) merges into the close after pick_far ({left: 1}) since a
    # Hoeffding bound on 1 and 2 counts never rejects; their futures merge likewise. So
    # P(pick_near) = 2/3, and after either pick P(place_left) = 2/3: the undemonstrated
    # FAR_RIGHT gets 1/3 * 1/3.
    agent = AlergiaAgent.learn(DEMOS, NAMES)
    assert len(agent.automaton.states) == 8  # start, 2 picks, 1 close, 2 places, open, home
    first, end = agent.model.distribution(())
    assert end == 0.0
    assert first[NAMES.index("pick_near")] == pytest.approx(2 / 3)
    assert first[NAMES.index("pick_far")] == pytest.approx(1 / 3)
    for prefix in (("pick_near", "close"), ("pick_far", "close")):
        probs, end = agent.model.distribution(_indices(prefix))
        assert probs[NAMES.index("place_left")] == pytest.approx(2 / 3) and end == 0.0
    probs, end = agent.model.distribution(_indices(NEAR_LEFT))
    assert end == pytest.approx(1.0) and probs.sum() == 0.0
    assert agent.language(10) == pytest.approx(
        {NEAR_LEFT: 4 / 9, NEAR_RIGHT: 2 / 9, FAR_LEFT: 2 / 9, FAR_RIGHT: 1 / 9}
    )


def test_a_prefix_the_automaton_cannot_follow_has_no_mass():
    agent = AlergiaAgent.learn(DEMOS, NAMES)
    for prefix in (("close",), ("pick_near", "open"), (*NEAR_LEFT, "home")):
        probs, end = agent.model.distribution(_indices(prefix))
        assert probs.sum() == 0.0 and end == 0.0


def test_the_language_sums_to_one_and_matches_brute_force_enumeration():
    # Oracle: every sequence of up to 6 of the 7 primitives (137,256), its probability read
    # from the state table; the language is finite (no sentence longer than 5).
    agent = AlergiaAgent.learn(DEMOS * 2 + [FAR_RIGHT], NAMES)
    oracle = _brute_force(agent.automaton, NAMES, 6)
    assert math.fsum(oracle.values()) == pytest.approx(1.0, abs=1e-12)
    assert agent.language(6) == pytest.approx(oracle, abs=1e-12)


@pytest.mark.parametrize(
    "valid",
    [
        (NEAR_LEFT, NEAR_RIGHT, FAR_LEFT, FAR_RIGHT),
        (NEAR_LEFT, FAR_RIGHT),
        (NEAR_LEFT, ("pick_near", "close", "open", "home"), ("home",)),
    ],
)
def test_precision_and_recall_match_the_brute_force_language(valid):
    agent = AlergiaAgent.learn(DEMOS, NAMES)
    oracle = _brute_force(agent.automaton, NAMES, 5)
    score = score_model_language(agent.model, valid)
    assert score.precision == pytest.approx(sum(oracle.get(s, 0.0) for s in valid), abs=1e-12)
    assert score.recall == sum(s in oracle for s in valid) / len(valid)
    assert score.support_size == len(oracle) == 4
    assert score.method == "exact"


def test_toolbox_precision_and_recall_against_the_tables_walk(languages):
    # The toolbox's three orders share items and homes, so merges make loops: an infinite
    # language. The oracle reads each valid sentence's probability off the state table.
    valid = sorted(languages[TOOLBOX])
    agent = AlergiaAgent.learn(valid[:2], gym.make(TOOLBOX).unwrapped.primitive_names)
    score = score_model_language(agent.model, valid)
    want = [_walk(agent.automaton, s) for s in valid]
    assert score.precision == pytest.approx(math.fsum(want), abs=1e-12)
    assert score.recall == sum(p > 0.0 for p in want) / len(valid)
    assert 0.0 < score.precision < 1.0 and score.support_size is None  # mass on other orders


def test_one_demonstration_gives_back_exactly_itself():
    agent = AlergiaAgent.learn([NEAR_LEFT], NAMES)
    assert agent.language(20) == {NEAR_LEFT: 1.0}
    assert score_model_language(agent.model, [NEAR_LEFT]).precision == 1.0


def test_one_demonstration_with_a_repeat_becomes_a_loop():
    # By hand: the second `a` (next: {<end>: 1}) merges into the first (next: {b: 1}), a
    # Hoeffding bound on one count never rejecting, so P(b | a) = P(end | a) = 1/2 and the
    # language is a (b a)^n with probability 2^-(n+1). At eps = 2 the bound is 0: any
    # difference rejects, and the demonstration comes back alone.
    names = ("a", "b")
    agent = AlergiaAgent.learn([("a", "b", "a")], names)
    language = agent.language(9)
    assert language == pytest.approx({("a",) + ("b", "a") * n: 0.5 ** (n + 1) for n in range(5)})
    assert AlergiaAgent.learn([("a", "b", "a")], names, eps=2.0).language(9) == {("a", "b", "a"): 1}


def test_default_eps_is_aalpys():
    from aalpy.learning_algs import run_Alergia

    assert inspect.signature(run_Alergia).parameters["eps"].default == DEFAULT_EPS
    assert AlergiaAgent.learn(DEMOS, NAMES).eps == DEFAULT_EPS


@pytest.mark.parametrize("eps", [0, -0.1, 2.5, True, "auto", float("nan")])
def test_bad_eps_is_rejected(eps):
    with pytest.raises(AgentError, match="eps must be a number in"):
        AlergiaAgent.learn(DEMOS, NAMES, eps=eps)


def test_bad_demonstrations_and_reserved_names_are_rejected():
    with pytest.raises(AgentError, match="demonstration 2: unknown primitive 'pik_near'"):
        learn_automaton([NEAR_LEFT, ("pik_near",)], NAMES)
    with pytest.raises(AgentError, match="no demonstrations"):
        learn_automaton([], NAMES)
    with pytest.raises(AgentError, match="may not be named '<end>'"):
        learn_automaton([("<end>",)], ("<end>", "a"))


def test_the_automaton_does_not_depend_on_the_demonstrations_order(languages):
    demos = sorted(languages[TOOLBOX]) * 3 + [tuple(sorted(languages[TOOLBOX])[0])]
    names = gym.make(TOOLBOX).unwrapped.primitive_names
    want = learn_automaton(demos, names)
    rng = np.random.default_rng(0)
    for _ in range(5):
        shuffled = [demos[i] for i in rng.permutation(len(demos))]
        assert learn_automaton(shuffled, names) == want


_LEARN = """
import sys
from agents.alergia import AlergiaAgent
from grammar.demos import read_demos
demos = read_demos(sys.argv[1])
names = sorted({p for d in demos for p in d})
AlergiaAgent.learn(demos, names, eps=float(sys.argv[3])).save(sys.argv[2])
"""


@pytest.mark.parametrize("eps", [DEFAULT_EPS, 1.0])
def test_the_automaton_does_not_depend_on_the_hash_seed(tmp_path, eps):
    # Sets of strings iterate in an order that changes with PYTHONHASHSEED: two processes
    # that differ in it learn from the toolbox-v1 pool and write the same file. At eps = 1
    # the Hoeffding test rejects some merges (more states than the chain's 10).
    demos = REPO / "envs" / "toolbox" / "data" / "compare_v1.demos"
    texts = []
    for seed in ("0", "12345"):
        out = tmp_path / f"seed{seed}"
        env = {**os.environ, "PYTHONHASHSEED": seed, "PYTHONPATH": str(REPO)}
        argv = [sys.executable, "-c", _LEARN, str(demos), str(out), str(eps)]
        subprocess.run(argv, check=True, env=env, cwd=REPO)
        texts.append((out / "automaton.json").read_text())
    assert texts[0] == texts[1]
    assert len(json.loads(texts[0])["states"]) > (10 if eps == 1.0 else 0)


# --- the closed loop ------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", [TTT, TOOLBOX])
def test_acts_in_the_env_within_its_language_under_the_masks(env_id, languages, masked_episode):
    env = gym.make(env_id)
    agent = build_alergia(sorted(languages[env_id]), env, seed=0)
    for seed in range(6):
        state, info = masked_episode(agent, env, seed)
        probs, end = agent.model.distribution(state.history)
        assert state.fallback_steps == 0 and (probs.sum() > 0.0 or end > 0.0), state.history
        assert info["is_success"] or env_id == TOOLBOX  # the toolbox's chain mixes orders


def test_mask_renormalises_and_the_fallback_starts_a_new_sentence():
    agent = AlergiaAgent.learn(DEMOS, NAMES, rng=np.random.default_rng(0))
    prefix = _indices(("pick_far", "close"))
    mask = np.array([name != "place_left" for name in NAMES])
    assert agent.action_distribution(prefix, mask)[NAMES.index("place_right")] == pytest.approx(1)
    slipped = np.array([name in ("home", "open") for name in NAMES])
    np.testing.assert_allclose(agent.action_distribution(prefix, slipped), slipped / 2)
    state = (SequenceState(prefix, prefix),)
    action, state = agent.predict(np.zeros(2), state, np.array([False]), True, slipped)
    assert NAMES[int(action)] == "home" and state[0].fallback_steps == 1
    action, state = agent.predict(np.zeros(2), state, np.array([False]), True)
    assert NAMES[int(action)] == "pick_near"  # from the initial state again


# --- files ----------------------------------------------------------------------------------


def test_save_load_round_trip(tmp_path, languages):
    names = gym.make(TOOLBOX).unwrapped.primitive_names
    agent = AlergiaAgent.learn(sorted(languages[TOOLBOX]), names, use_masks=False, eps=0.5)
    agent.save(tmp_path / "alergia")
    assert {p.name for p in (tmp_path / "alergia").iterdir()} == {"agent.json", "automaton.json"}
    loaded = AlergiaAgent.load(tmp_path / "alergia", rng=np.random.default_rng(0))
    assert loaded.automaton == agent.automaton
    assert (loaded.kind, loaded.eps, loaded.uses_masks) == ("alergia", 0.5, False)
    assert loaded.primitive_names == agent.primitive_names
    assert loaded.language(25) == agent.language(25)
    agent.rng = np.random.default_rng(0)
    obs = np.zeros((50, 2))
    np.testing.assert_array_equal(loaded.predict(obs)[0], agent.predict(obs)[0])


def _saved(tmp_path) -> Path:
    directory = tmp_path / "agent"
    AlergiaAgent.learn(DEMOS, NAMES).save(directory)
    return directory


def _edit_automaton(directory: Path, change) -> None:
    path = directory / "automaton.json"
    document = json.loads(path.read_text())
    change(document)
    path.write_text(json.dumps(document))


def _edit_meta(directory: Path, change) -> None:
    path = directory / "agent.json"
    meta = json.loads(path.read_text())
    change(meta)
    path.write_text(json.dumps(meta))


def _first_next(document) -> list:
    return document["states"][0]["next"]["pick_near"]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(version=2), r"automaton.json: not a mpgrammar.automaton v1 file"),
        (lambda d: d.update(states={}), r"'states' must be a list"),
        (lambda d: d.update(states=[]), r"automaton.json: the automaton has no state"),
        (lambda d: d["states"][0].pop("end"), r"state 0 must be an object with 'end' and 'next'"),
        (lambda d: d["states"][1].update(end="1"), r"state 1: 'end' must be a number"),
        (lambda d: d["states"][0].update(next=[]), r"state 0: 'next' must be an object"),
        (lambda d: _first_next(d).__setitem__(1, "0.5"), r"'pick_near' must map to \[target"),
        (lambda d: _first_next(d).__setitem__(0, True), r"'pick_near' must map to \[target"),
        (lambda d: _first_next(d).append(3), r"'pick_near' must map to \[target"),
        (lambda d: _first_next(d).__setitem__(0, 99), r"state 0: 'pick_near' goes to state 99"),
        (lambda d: _first_next(d).__setitem__(1, 0.5), r"state 0: probabilities sum to 0.8333"),
        (lambda d: _first_next(d).__setitem__(1, -0.1), r"state 0: a probability outside"),
    ],
)
def test_loader_names_the_fault_in_the_automaton(tmp_path, edit, message):
    directory = _saved(tmp_path)
    _edit_automaton(directory, edit)
    with pytest.raises(AgentError, match=message):
        AlergiaAgent.load(directory)


def test_loader_refuses_a_primitive_the_agent_does_not_have(tmp_path):
    directory = _saved(tmp_path)

    def rename(document):
        document["states"][0]["next"]["pick_nearer"] = document["states"][0]["next"].pop(
            "pick_near"
        )

    _edit_automaton(directory, rename)
    with pytest.raises(AgentError, match="agent.json: automaton primitive 'pick_nearer' is not"):
        AlergiaAgent.load(directory)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda m: m.update(format="mpgrammar.ngram_agent"), "not a mpgrammar.alergia_agent v1"),
        (lambda m: m.update(eps="0.05"), "entry 'eps' must be an integer or a number"),
        (lambda m: m.update(eps=3), r"eps must be a number in \(0, 2\]"),
        (lambda m: m.update(use_masks=1), "entry 'use_masks' must be true or false"),
        (lambda m: m.update(primitive_names=[1, 2]), "primitive_names must all be strings"),
        (lambda m: m.pop("automaton"), "entry 'automaton' is missing"),
        (lambda m: m.update(automaton="../automaton.json"), "must name a file inside"),
        (lambda m: m.update(automaton="missing.json"), "missing.json: cannot read automaton"),
    ],
)
def test_loader_names_the_fault_in_the_metadata(tmp_path, edit, message):
    directory = _saved(tmp_path)
    _edit_meta(directory, edit)
    with pytest.raises(AgentError, match=message):
        AlergiaAgent.load(directory)


def test_loader_refuses_non_json_and_oversized_files(tmp_path, monkeypatch):
    directory = _saved(tmp_path)
    size = (directory / "automaton.json").stat().st_size
    monkeypatch.setenv("MPGRAMMAR_MAX_FILE_BYTES", str(size - 1))
    with pytest.raises(LimitError, match="automaton file of .* bytes exceeds the limit"):
        AlergiaAgent.load(directory)
    monkeypatch.delenv("MPGRAMMAR_MAX_FILE_BYTES")
    (directory / "automaton.json").write_text('{"format": NaN}')
    with pytest.raises(AgentError, match="automaton.json: invalid JSON"):
        read_automaton(directory / "automaton.json")
