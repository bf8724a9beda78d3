"""Demonstrations as a Minari dataset: written by ``envs.datasets`` and ``mpgrammar demos
--minari``, loaded back with ``minari.load_dataset``; bad IDs and taken ones are named errors."""

from __future__ import annotations

import os

import numpy as np
import pytest

from envs.datasets import check_new_dataset, default_datasets_path, write_minari_dataset
from envs.errors import EnvError
from envs.registry import get_task, register_envs

minari = pytest.importorskip("minari")
DATASET = "mpgrammar/tictactoe/demos-v0"


def test_demonstrations_load_back_with_minari(tmp_path, monkeypatch):
    register_envs()
    task = get_task("tictactoe")
    demos = task.demonstration_sequences(3)
    monkeypatch.delenv("MINARI_DATASETS_PATH", raising=False)
    output = write_minari_dataset(task.env_id, demos, DATASET, tmp_path, seed=5)
    assert output.path == tmp_path / DATASET and output.episodes == 3 and output.steps == 15
    assert "MINARI_DATASETS_PATH" not in os.environ  # set only while writing

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    dataset = minari.load_dataset(DATASET)
    assert dataset.total_episodes == 3 and dataset.total_steps == 15
    env = dataset.recover_environment()
    names = env.unwrapped.primitive_names
    for demo, episode, seed in zip(demos, dataset.iterate_episodes(), (5, 6, 7), strict=True):
        assert [names[a] for a in episode.actions] == list(demo)
        assert episode.observations.shape == (len(demo) + 1, env.observation_space.shape[0])
        assert episode.terminations[-1] and episode.rewards.sum() > 0
        # the first observation is the env's at that reset seed
        first, _ = env.reset(seed=seed)
        np.testing.assert_allclose(episode.observations[0], first, rtol=1e-6)
        masks = episode.infos["action_mask"]
        assert (
            masks.shape == (len(demo) + 1, len(names))
            and masks[np.arange(5), episode.actions].all()
        )
    env.close()


def test_a_taken_or_malformed_id_is_refused_before_any_work(tmp_path):
    (tmp_path / DATASET).mkdir(parents=True)
    with pytest.raises(EnvError, match="exists"):
        check_new_dataset(DATASET, tmp_path)
    with pytest.raises(EnvError, match="malformed"):
        check_new_dataset("no version", tmp_path)
    with pytest.raises(EnvError, match="malformed"):
        check_new_dataset("demos", tmp_path)


def test_default_path_is_minaris_variable_or_under_out(tmp_path, monkeypatch):
    monkeypatch.delenv("MINARI_DATASETS_PATH", raising=False)
    assert default_datasets_path(tmp_path) == tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", "/data/minari")
    assert str(default_datasets_path(tmp_path)) == "/data/minari"


@pytest.mark.slow
def test_demos_command_writes_a_minari_dataset(tmp_path, monkeypatch, capsys):
    from experiments.cli import main

    monkeypatch.delenv("MINARI_DATASETS_PATH", raising=False)
    argv = ["demos", "tictactoe", "--n", "2", "--out", str(tmp_path), "--minari", DATASET]
    assert main(argv) == 0
    assert "2 episodes" in capsys.readouterr().out
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    assert minari.load_dataset(DATASET).total_episodes == 2
    assert main(argv) == 2  # taken: refused before recording
    assert "exists" in capsys.readouterr().err
