"""Saved agents load without running anything from their files (issue 15, item 1)."""

from __future__ import annotations

import base64
import dataclasses
import json
import os
import pickle
import shutil
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from agents.errors import AgentError
from agents.evaluation import evaluate_agent
from agents.gating import GatingAgent, make_primitive_env
from agents.pcfg_policy import PCFGPolicy
from agents.registry import load_saved_agent
from agents.training import train_gating
from grammar.text import read_grammar

TTT = "MPGrammarTest/SymbolicTicTacToe-v0"
TOOLBOX = "MPGrammarTest/SymbolicToolbox-v0"


TICTACTOE_DATA = Path(__file__).resolve().parents[2] / "envs" / "tictactoe" / "data"


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[GatingAgent, Path]:
    out = tmp_path_factory.mktemp("trained")
    result = train_gating(
        "grammar-ppo",
        TTT,
        128,
        seed=0,
        out_dir=out,
        grammar=read_grammar(TICTACTOE_DATA / "tictactoe_fig4b.pcfg"),
        eval_every=128,
        eval_episodes=2,
        tensorboard=False,
    )
    return result.agent, out / "agent"


class _Touch:
    """Unpickling this creates a file: the witness that code from a file ran."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (os.system, (f"touch {self.path}",))


def _copy(agent_dir: Path, tmp_path: Path, name: str = "agent") -> Path:
    return Path(shutil.copytree(agent_dir, tmp_path / name))


def _actions(agent: GatingAgent, seed: int, deterministic: bool) -> list[int]:
    agent.model.set_random_seed(seed)
    env = agent.wrap_env(gym.make(TTT))
    actions = []
    for episode in range(5):
        obs, _ = env.reset(seed=seed + episode)
        done = False
        while not done:
            masks = env.get_wrapper_attr("action_masks")()
            action, _ = agent.predict(obs, deterministic=deterministic, action_masks=masks)
            actions.append(int(action))
            obs, _, terminated, truncated, _ = env.step(int(action))
            done = terminated or truncated
    return actions


def test_the_trained_agent_loads_and_acts_identically(trained):
    agent, directory = trained
    assert {p.name for p in directory.iterdir()} == {
        "agent.json",
        "policy.pt",
        "model.zip",
        "grammar.pcfg",
    }
    loaded = load_saved_agent(directory)
    assert loaded.kind == "grammar-ppo" and loaded.grammar == agent.grammar
    for deterministic in (True, False):
        assert _actions(loaded, 7, deterministic) == _actions(agent, 7, deterministic)
    results = []
    for candidate in (agent, loaded):
        candidate.model.set_random_seed(3)
        result = evaluate_agent(candidate, gym.make(TTT), 10, seed=3)
        results.append(dataclasses.replace(result, wall_clock_s=0.0))
    assert results[0] == results[1]


def _crafted_model_zip(source: Path, target: Path, witness: Path) -> None:
    with zipfile.ZipFile(source) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(members["data"])
    data["policy_class"][":serialized:"] = base64.b64encode(pickle.dumps(_Touch(witness))).decode()
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(target, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)


def test_a_crafted_model_zip_runs_nothing(trained, tmp_path):
    _, directory = trained
    witness = tmp_path / "pwned"
    agent_dir = _copy(directory, tmp_path)
    _crafted_model_zip(directory / "model.zip", agent_dir / "model.zip", witness)
    loaded = GatingAgent.load(agent_dir)  # reads policy.pt; model.zip is never opened
    assert loaded.kind == "grammar-ppo" and not witness.exists()
    # A format-1 directory holds model.zip alone: refused, nothing read.
    (agent_dir / "policy.pt").unlink()
    meta = {"format": "mpgrammar.gating_agent", "version": 1, "agent": "grammar-ppo"}
    (agent_dir / "agent.json").write_text(json.dumps(meta))
    with pytest.raises(AgentError, match="by unpickling entries of the file.*--trust-pickle"):
        load_saved_agent(agent_dir)
    assert not witness.exists()
    # The check of the test itself: SB3's own loader does run it.
    with pytest.raises(AgentError, match="not a readable SB3 MaskablePPO file"):
        GatingAgent.load(agent_dir, trust_pickle=True)
    assert witness.exists()


def test_crafted_policy_weights_run_nothing(trained, tmp_path):
    _, directory = trained
    witness = tmp_path / "pwned"
    agent_dir = _copy(directory, tmp_path)
    torch.save({"mlp_extractor.policy_net.0.weight": _Touch(witness)}, agent_dir / "policy.pt")
    with pytest.raises(AgentError, match=r"policy.pt: not a policy weights file: it holds pickled"):
        load_saved_agent(agent_dir)
    assert not witness.exists()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"grammar": "/etc/passwd"}, r"entry 'grammar' must name a file inside"),
        ({"grammar": "../../../../etc/passwd"}, r"entry 'grammar' must name a file inside"),
        ({"grammar": 42}, r"entry 'grammar' must be a string, got 42"),
        ({"policy": "."}, r"entry 'policy' must name a file inside"),
        ({"algorithm": "DQN"}, r"algorithm 'DQN' is not the one of a grammar-ppo agent"),
        ({"observation_space": {"type": "Box"}}, r"not a space written by mpgrammar"),
        ({"policy_kwargs": {"activation_fn": "os.system"}}, r"policy_kwargs entry 'activation_fn'"),
        ({"ppo": {"n_steps": 0}}, r"ppo entry 'n_steps' must be positive"),
        ({"version": True}, r"not a mpgrammar.gating_agent v1 or v2 file"),
        ({"agent": ["ppo"]}, r"entry 'agent' must be a string"),
    ],
)
def test_malformed_metadata_is_named_and_nothing_outside_is_read(
    trained, tmp_path, change, message
):
    _, directory = trained
    agent_dir = _copy(directory, tmp_path)
    meta = json.loads((agent_dir / "agent.json").read_text())
    meta.update(change)
    (agent_dir / "agent.json").write_text(json.dumps(meta))
    with pytest.raises(AgentError, match=message):
        GatingAgent.load(agent_dir)


def test_a_symbolic_link_out_of_the_directory_is_refused(trained, tmp_path):
    _, directory = trained
    agent_dir = _copy(directory, tmp_path)
    (agent_dir / "grammar.pcfg").unlink()
    (agent_dir / "grammar.pcfg").symlink_to("/etc/passwd")
    with pytest.raises(AgentError, match="must name a file inside"):
        GatingAgent.load(agent_dir)


def test_missing_and_corrupt_files_are_named(trained, tmp_path):
    _, directory = trained
    agent_dir = _copy(directory, tmp_path)
    (agent_dir / "policy.pt").write_bytes((directory / "policy.pt").read_bytes()[:3000])
    with pytest.raises(AgentError, match=r"policy.pt: not a readable policy weights file"):
        GatingAgent.load(agent_dir)
    (agent_dir / "policy.pt").unlink()
    with pytest.raises(AgentError, match=r"agent/policy.pt: no such policy weights file"):
        GatingAgent.load(agent_dir)
    (agent_dir / "model.zip").unlink()
    with pytest.raises(AgentError, match=r"agent/model.zip: no such SB3 model file"):
        GatingAgent.load(agent_dir, trust_pickle=True)


def test_an_agent_of_another_env_is_refused_by_its_spaces(trained):
    agent, _ = trained
    agent.check_env(gym.make(TTT), TTT)
    with pytest.raises(AgentError, match=r"trained on another env: its observation space is Box"):
        agent.check_env(gym.make(TOOLBOX), TOOLBOX)


def test_an_env_without_named_primitives_is_refused():
    with pytest.raises(AgentError, match="'CartPole-v1' is not a primitive-level env"):
        make_primitive_env("CartPole-v1")


def test_pcfg_policy_metadata_is_typed(tmp_path, tictactoe_grammar):
    from envs.tictactoe.logic import PRIMITIVES

    PCFGPolicy(tictactoe_grammar, PRIMITIVES, rng=np.random.default_rng(0)).save(tmp_path / "p")
    assert PCFGPolicy.load(tmp_path / "p").grammar == tictactoe_grammar
    for change, message in [
        ({"grammar": "/etc/passwd"}, "must name a file inside"),
        ({"primitive_names": "abc"}, "entry 'primitive_names' must be a list"),
        ({"primitive_names": [1, 2]}, "primitive_names must all be strings"),
        ({"use_masks": "yes"}, "entry 'use_masks' must be true or false"),
        ({"mode": None}, "entry 'mode' must be a string"),
    ]:
        meta = json.loads((tmp_path / "p" / "agent.json").read_text())
        meta.update(change)
        (tmp_path / "q").mkdir(exist_ok=True)
        shutil.copy(tmp_path / "p" / "grammar.pcfg", tmp_path / "q")
        (tmp_path / "q" / "agent.json").write_text(json.dumps(meta))
        with pytest.raises(AgentError, match=message):
            PCFGPolicy.load(tmp_path / "q")
