"""Demonstrations as a Minari dataset, the Farama format that offline-RL and imitation libraries
read (``minari.load_dataset``).

The dataset is at the level the agents act on: each demonstrated primitive sequence is executed
open loop in the task's registered env (demonstration ``i`` from ``reset(seed=seed + i)``) and
written with ``minari.create_dataset_from_buffers`` (``minari.DataCollector`` would need jax
for its buffers), so an episode holds the env's observations, the primitive indices as actions,
the rewards, the terminations/truncations and, in ``infos["action_mask"]``, the feasibility
mask at each observation (what masked imitation needs). A demonstration stops where the env ends
the episode (the toolbox ends at the eighth hand-over, before the last ``home``). The joint-level
recordings stay in ``TASK_trajectories.npz`` (``envs.recording``).

Where the dataset goes: Minari keeps datasets under ``$MINARI_DATASETS_PATH`` (else
``~/.minari/datasets``). :func:`write_minari_dataset` takes the folder explicitly and sets the
variable only while it writes, so nothing lands in the home folder unless asked; to load the
dataset back, point ``MINARI_DATASETS_PATH`` at the same folder.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from envs.errors import EnvError
from envs.registry import make_env

ALGORITHM_NAME = "mpgrammar scripted demonstrations (primitive sequences executed open loop)"
CODE_PERMALINK = "https://github.com/mpgrammar/mpgrammar"


@dataclass(frozen=True, slots=True)
class MinariOutput:
    """What :func:`write_minari_dataset` wrote.

    Attributes:
        dataset_id: the dataset's Minari ID.
        path: the dataset's folder (``datasets_path / dataset_id``).
        episodes: episodes written (one per demonstration).
        steps: primitives executed over all episodes.
    """

    dataset_id: str
    path: Path
    episodes: int
    steps: int


def default_datasets_path(out_dir: str | Path) -> Path:
    """Where ``mpgrammar demos --minari`` writes: ``$MINARI_DATASETS_PATH`` when set (where
    ``minari.load_dataset`` looks), else ``out_dir/minari`` (never the home folder unasked)."""
    configured = os.environ.get("MINARI_DATASETS_PATH")
    return Path(configured) if configured else Path(out_dir) / "minari"


@contextlib.contextmanager
def minari_datasets_path(path: str | Path) -> Iterator[Path]:
    """``MINARI_DATASETS_PATH`` set to ``path`` (created) inside the block, restored after."""
    folder = Path(path).absolute()
    folder.mkdir(parents=True, exist_ok=True)
    previous = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(folder)
    try:
        yield folder
    finally:
        if previous is None:
            del os.environ["MINARI_DATASETS_PATH"]
        else:
            os.environ["MINARI_DATASETS_PATH"] = previous


def _minari() -> Any:
    try:
        import minari
    except ImportError:
        raise EnvError("Minari is not installed: pip install 'minari[hdf5]'") from None
    return minari


def check_new_dataset(dataset_id: str, datasets_path: str | Path) -> None:
    """Fail before any work if ``dataset_id`` is malformed or already in ``datasets_path``.

    Raises:
        EnvError: Minari or its HDF5 backend is missing, a malformed ID, or a taken one.
    """
    _minari()
    try:
        import h5py  # noqa: F401  (Minari's HDF5 storage, imported only when it writes)
    except ImportError:
        raise EnvError("Minari's HDF5 storage needs h5py: pip install 'minari[hdf5]'") from None
    from minari.utils import parse_dataset_id

    try:
        _, _, version = parse_dataset_id(dataset_id)
    except (ValueError, TypeError):
        version = None
    if version is None:
        raise EnvError(
            f"Minari dataset ID {dataset_id!r} is malformed: expected "
            "'(namespace/)name-v<version>', e.g. 'mpgrammar/tictactoe/demos-v0'"
        )
    if (Path(datasets_path) / dataset_id).exists():
        raise EnvError(f"{Path(datasets_path) / dataset_id}: a Minari dataset of that ID exists")


def write_minari_dataset(
    env_id: str,
    demonstrations: Sequence[Sequence[str]],
    dataset_id: str,
    datasets_path: str | Path,
    seed: int = 0,
    description: str = "",
) -> MinariOutput:
    """Execute the demonstrations in ``env_id`` and save them as the Minari dataset ``dataset_id``.

    Args:
        env_id: the task's registered env.
        demonstrations: primitive-name sequences.
        dataset_id: Minari's ``(namespace/)(env_name/)dataset_name(-v[version])``.
        datasets_path: the folder that holds Minari datasets (``MINARI_DATASETS_PATH``).
        seed: demonstration ``i`` starts from ``reset(seed=seed + i)``.
        description: the dataset's description (default: what it holds).

    Raises:
        EnvError: Minari is not installed, no demonstrations, a primitive the env does not
            have, a malformed ID or a dataset of that ID already there.
    """
    minari = _minari()
    if not demonstrations:
        raise EnvError("no demonstrations to write")
    with minari_datasets_path(datasets_path) as folder:
        check_new_dataset(dataset_id, folder)
        env = make_env(env_id)
        names = tuple(env.unwrapped.primitive_names)
        index = {name: i for i, name in enumerate(names)}
        for number, demo in enumerate(demonstrations, 1):
            unknown = [name for name in demo if name not in index]
            if unknown or not demo:
                what = f"unknown primitive {unknown[0]!r}" if unknown else "empty"
                raise EnvError(f"demonstration {number}: {what} (the env has {', '.join(names)})")
        try:
            buffers = [
                _episode(env, [index[name] for name in demo], i, seed + i)
                for i, demo in enumerate(demonstrations)
            ]
            text = description or (
                f"{len(demonstrations)} demonstrations of {env_id}: primitive sequences executed "
                "open loop in the env (observation before each primitive, action = primitive "
                f"index in the order {', '.join(names)}; infos['action_mask'] = the feasible "
                "primitives at each observation)"
            )
            try:
                dataset = minari.create_dataset_from_buffers(
                    dataset_id=dataset_id,
                    buffer=buffers,
                    env=env,
                    eval_env=env.spec,
                    algorithm_name=ALGORITHM_NAME,
                    code_permalink=CODE_PERMALINK,
                    author="mpgrammar",
                    author_email="mpgrammar@example.invalid",
                    description=text,
                    data_format="hdf5",
                )
            except ValueError as error:  # Minari's word for a malformed or taken ID
                raise EnvError(f"Minari dataset {dataset_id!r}: {error}") from None
        finally:
            env.close()
        steps = sum(len(b.rewards) for b in buffers)
        return MinariOutput(dataset_id, folder / dataset_id, dataset.total_episodes, steps)


def _episode(env: Any, actions: Sequence[int], episode_id: int, seed: int) -> Any:
    """One demonstration executed from ``reset(seed=seed)``, as Minari's ``EpisodeBuffer``:
    ``n + 1`` observations and masks for the ``n`` primitives executed."""
    from minari.data_collector import EpisodeBuffer

    observation, _ = env.reset(seed=seed)
    observations = [observation]
    masks = [np.asarray(env.unwrapped.action_masks(), dtype=bool)]
    rewards: list[float] = []
    terminations: list[bool] = []
    truncations: list[bool] = []
    for action in actions:
        observation, reward, terminated, truncated, _ = env.step(action)
        observations.append(observation)
        masks.append(np.asarray(env.unwrapped.action_masks(), dtype=bool))
        rewards.append(float(reward))
        terminations.append(bool(terminated))
        truncations.append(bool(truncated))
        if terminated or truncated:
            break
    return EpisodeBuffer(
        id=episode_id,
        seed=seed,
        observations=observations,
        actions=list(actions[: len(rewards)]),
        rewards=rewards,
        terminations=terminations,
        truncations=truncations,
        infos={"action_mask": masks},
    )
