"""A vector env whose worker processes each step a group of envs: work balanced across cores.

Gymnasium's ``AsyncVectorEnv`` runs one env per process and waits at every ``step`` for the slowest
one. A primitive lasts 160-570 physics steps, so with one env per worker the worker with the shorter
primitive idles for a large part of every step (the README's "Benchmarks" gives the measured
speed-ups). :class:`GroupedVectorEnv` puts ``num_envs / num_workers`` envs in each of
``num_workers`` processes; a worker steps its group one env after the other, so what each worker
does per vector step is a sum of several primitive durations, whose spread relative to its mean
shrinks like ``1 / sqrt(group size)``, and the workers finish close together. That still leaves a
barrier at every step; :meth:`GroupedVectorEnv.send` and :meth:`GroupedVectorEnv.recv` remove it
(EnvPool's asynchronous scheme): ``recv(batch_size)`` returns the first envs to finish, whose next
actions the caller sends while the workers go on with the others. ``mpgrammar bench envs`` measures
both against one process.

The semantics are those of ``gymnasium.vector.SyncVectorEnv`` with the same envs (the tests
compare the two step by step): batched observations, rewards, terminations, truncations; infos
batched with ``_key`` masks by :func:`add_info` (Gymnasium's convention); autoreset
``NEXT_STEP`` (the default), ``SAME_STEP`` or ``DISABLED``; ``reset(seed=s)`` seeds env ``i``
with ``s + i``.

Example::

    from envs.vector import make_grouped_vec
    vec = make_grouped_vec("MPGrammar/ToolboxAssembly-v0", num_envs=8, num_workers=2)
    obs, info = vec.reset(seed=0)
    obs, reward, terminated, truncated, info = vec.step(vec.action_space.sample())
    masks = info["action_mask"]                    # (8, n_primitives)

    vec.async_reset(seed=0)                        # asynchronous collection
    for _ in range(100):
        obs, reward, terminated, truncated, info = vec.recv(batch_size=4)
        ids = info["env_id"]                       # which envs these rows are
        vec.send(policy(obs, info["action_mask"]), ids)
    vec.recv(batch_size=vec.num_pending)           # collect what is still in flight
    vec.close()
"""

from __future__ import annotations

import multiprocessing as mp
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any, cast

import cloudpickle
import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, concatenate, create_empty_array, iterate

from envs.errors import EnvError

EnvFn = Callable[[], gym.Env]


def _worker(conn: Connection, payload: bytes, autoreset: str) -> None:
    """Own a group of envs; answer commands from the parent until ``close``.

    Every answer is ``(True, result)`` or ``(False, formatted traceback)``.
    """
    envs: list[gym.Env] = []
    try:
        envs = [fn() for fn in cloudpickle.loads(payload)]
        pending_reset = [False] * len(envs)
        conn.send((True, None))
        while True:
            command, data = conn.recv()
            try:
                if command == "reset":
                    seeds, options = data
                    results: list[Any] = [
                        e.reset(seed=s, options=options) for e, s in zip(envs, seeds, strict=True)
                    ]
                    pending_reset = [False] * len(envs)
                    conn.send((True, results))
                elif command == "step":
                    results = []  # (obs, reward, terminated, truncated, info) per env
                    for i, (env, action) in enumerate(zip(envs, data, strict=True)):
                        result, pending_reset[i] = _step_one(
                            env, action, pending_reset[i], autoreset
                        )
                        results.append(result)
                    conn.send((True, results))
                elif command == "reset_one":
                    i, seed, options = data
                    obs, info = envs[i].reset(seed=seed, options=options)
                    pending_reset[i] = False
                    conn.send((True, (i, (obs, 0.0, False, False, info))))
                elif command == "step_one":
                    i, action = data
                    result, pending_reset[i] = _step_one(
                        envs[i], action, pending_reset[i], autoreset
                    )
                    conn.send((True, (i, result)))
                elif command == "call":
                    name, args, kwargs = data
                    values = []
                    for env in envs:
                        attr = env.get_wrapper_attr(name)
                        values.append(attr(*args, **kwargs) if callable(attr) else attr)
                    conn.send((True, values))
                elif command == "close":
                    conn.send((True, None))
                    return
                else:
                    raise EnvError(f"unknown worker command {command!r}")
            except Exception:  # noqa: BLE001 - reported to the parent, which raises
                conn.send((False, traceback.format_exc()))
    except Exception:  # noqa: BLE001 - construction failed
        conn.send((False, traceback.format_exc()))
    finally:
        for env in envs:
            env.close()
        conn.close()


def _step_one(
    env: gym.Env, action: Any, pending_reset: bool, autoreset: str
) -> tuple[tuple[Any, float, bool, bool, dict[str, Any]], bool]:
    """One env's part of a vector step, as ``SyncVectorEnv`` does it; returns the step's
    ``(obs, reward, terminated, truncated, info)`` and whether the env must reset next step."""
    if autoreset == AutoresetMode.NEXT_STEP.value and pending_reset:
        obs, info = env.reset()
        return (obs, 0.0, False, False, info), False
    if autoreset == AutoresetMode.DISABLED.value and pending_reset:
        raise EnvError("autoreset is disabled and this env ended: reset it before stepping")
    obs, reward, terminated, truncated, info = env.step(action)
    done = bool(terminated or truncated)
    if autoreset == AutoresetMode.SAME_STEP.value and done:
        final = {"final_obs": obs, "final_info": info}
        obs, info = env.reset()
        info = {**info, **final}
        return (obs, float(reward), bool(terminated), bool(truncated), info), False
    return (obs, float(reward), bool(terminated), bool(truncated), info), done


class GroupedVectorEnv(VectorEnv):
    """``len(env_fns)`` envs in ``num_workers`` processes, each stepping a contiguous group.

    Args:
        env_fns: functions that create the envs (pickled with cloudpickle, so lambdas work);
            all must have the same observation and action spaces.
        num_workers: processes; the envs are split into groups as equal as possible, env ``i``
            in group ``i * num_workers // num_envs``.
        autoreset_mode: as for Gymnasium's vector envs.
        context: a ``multiprocessing`` start method (``fork``, ``spawn``, ``forkserver``) or
            None for the platform's default.

    Raises:
        EnvError: no envs, ``num_workers`` outside ``1..len(env_fns)``, or a worker failed
            (its traceback is in the message).
    """

    def __init__(
        self,
        env_fns: Sequence[EnvFn],
        num_workers: int = 2,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        context: str | None = None,
    ) -> None:
        self._conns: list[Connection] = []
        self._processes: list[Any] = []
        if not env_fns:
            raise EnvError("GroupedVectorEnv needs at least one env function")
        if not 1 <= num_workers <= len(env_fns):
            raise EnvError(f"num_workers must be in 1..{len(env_fns)}, got {num_workers}")
        self.num_envs = len(env_fns)
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        dummy = env_fns[0]()
        self.metadata = {**dummy.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = None
        self.spec = dummy.spec
        self.single_observation_space = dummy.observation_space
        self.single_action_space = dummy.action_space
        dummy.close()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._groups = [
            [i for i in range(self.num_envs) if i * num_workers // self.num_envs == w]
            for w in range(num_workers)
        ]
        #: env id -> (its worker, its index in that worker's group)
        self._slots = [(w, k) for w, group in enumerate(self._groups) for k in range(len(group))]
        # typeshed types get_context of a non-literal name as a BaseContext without Process.
        ctx: Any = mp.get_context(context)
        self._in_flight: set[int] = set()
        self._ready: list[tuple[int, Any]] = []
        self.closed = False
        for group in self._groups:
            parent, child = ctx.Pipe()
            payload = cloudpickle.dumps([env_fns[i] for i in group])
            process = ctx.Process(
                target=_worker, args=(child, payload, self.autoreset_mode.value), daemon=True
            )
            process.start()
            child.close()
            self._conns.append(parent)
            self._processes.append(process)
        self._receive_all()

    @property
    def num_workers(self) -> int:
        """The number of worker processes."""
        return len(self._groups)

    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset every env; ``seed`` an int (env ``i`` gets ``seed + i``), a list, or None."""
        self._require_idle("reset")
        seeds = self._seeds(seed)
        for conn, group in zip(self._conns, self._groups, strict=True):
            conn.send(("reset", ([seeds[i] for i in group], options)))
        results = self._receive_all()
        observations: list[Any] = []
        infos: dict[str, Any] = {}
        for i, (obs, info) in enumerate(results):
            observations.append(obs)
            add_info(infos, info, i, self.num_envs)
        return self._batch(observations), infos

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step every env with its action; the batched results, as ``SyncVectorEnv.step``."""
        self._require_idle("step")
        per_env = list(iterate(self.action_space, actions))
        for conn, group in zip(self._conns, self._groups, strict=True):
            conn.send(("step", [per_env[i] for i in group]))
        return self._batch_steps(self._receive_all())

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` of every env (or read attribute ``name``); one value per env."""
        self._require_idle("call")
        for conn in self._conns:
            conn.send(("call", (name, args, kwargs)))
        return tuple(self._receive_all())

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name`` of every env."""
        return self.call(name)

    # -- asynchronous collection (EnvPool's send/recv) ------------------------------------------

    def async_reset(self, seed: int | Sequence[int | None] | None = None) -> None:
        """Start resetting every env; the results arrive through :meth:`recv` (reward 0)."""
        self._require_idle("async_reset")
        seeds = self._seeds(seed)
        for env_id in range(self.num_envs):
            self._send_one(env_id, "reset_one", (seeds[env_id], None))

    @property
    def num_pending(self) -> int:
        """Requests sent (``send``, ``async_reset``) whose results ``recv`` has not returned."""
        return len(self._in_flight) + len(self._ready)

    def send(self, actions: Any, env_ids: Sequence[int] | np.ndarray) -> None:
        """Start stepping envs ``env_ids`` with ``actions`` (one per id, in the same order).

        Each worker steps the envs it was sent, one after the other, and answers each as soon
        as it is done, so a worker is never idle while it has envs to step. An env that ended
        is reset by its next step (``NEXT_STEP`` semantics; the action is then ignored).

        Raises:
            EnvError: an env id is out of range or already has a request in flight.
        """
        ids = [int(i) for i in np.asarray(env_ids).reshape(-1)]
        per_env = list(iterate(batch_space(self.single_action_space, len(ids)), actions))
        if len(per_env) != len(ids):
            raise EnvError(f"send got {len(per_env)} actions for {len(ids)} env ids")
        for env_id, action in zip(ids, per_env, strict=True):
            self._send_one(env_id, "step_one", (action,))

    def recv(self, batch_size: int = 1) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        """The first ``batch_size`` envs to finish their request, in the order they finished:
        ``(obs, rewards, terminations, truncations, infos)`` batched over those envs, with
        ``infos["env_id"]`` naming them (as EnvPool's ``recv``).

        Raises:
            EnvError: fewer than ``batch_size`` requests are in flight, or a worker failed.
        """
        if not 1 <= batch_size <= self.num_pending:
            raise EnvError(
                f"recv({batch_size}) with {self.num_pending} requests "
                "in flight: send actions (or async_reset) first"
            )
        while len(self._ready) < batch_size:
            ready = cast(list[Connection], wait(self._conns))
            for conn in ready:
                worker = self._conns.index(conn)
                ok, value = conn.recv()
                if not ok:
                    self.close()
                    raise EnvError(f"GroupedVectorEnv worker {worker} failed:\n{value}")
                local, result = value
                env_id = self._groups[worker][local]
                self._in_flight.discard(env_id)
                self._ready.append((env_id, result))
        batch, self._ready = self._ready[:batch_size], self._ready[batch_size:]
        return self._batch_steps(
            [(obs, r, te, tr, {**info, "env_id": i}) for i, (obs, r, te, tr, info) in batch]
        )

    def _send_one(self, env_id: int, command: str, data: tuple[Any, ...]) -> None:
        if not 0 <= env_id < self.num_envs:
            raise EnvError(f"env id {env_id} out of range 0..{self.num_envs - 1}")
        if env_id in self._in_flight:
            raise EnvError(f"env {env_id} already has a request in flight: recv it first")
        worker, local = self._slots[env_id]
        self._conns[worker].send((command, (local, *data)))
        self._in_flight.add(env_id)

    def _require_idle(self, what: str) -> None:
        if self.num_pending:
            raise EnvError(
                f"{what} while {self.num_pending} asynchronous requests "
                "are pending: recv them first"
            )

    def close_extras(self, **kwargs: Any) -> None:
        """Stop the workers (waits up to 5 s each, then terminates)."""
        for conn in self._conns:
            try:
                conn.send(("close", None))
                if conn.poll(5):
                    conn.recv()
            except (BrokenPipeError, EOFError, OSError):
                pass
            conn.close()
        for process in self._processes:
            process.join(timeout=5)
            if process.is_alive():
                process.terminate()

    def _seeds(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        if seed is None or isinstance(seed, int | np.integer):
            return [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise EnvError(f"reset got {len(seeds)} seeds for {self.num_envs} envs")
        return seeds

    def _batch(self, observations: list[Any]) -> Any:
        out: Any = create_empty_array(self.single_observation_space, n=len(observations))
        return concatenate(self.single_observation_space, observations, out)

    def _batch_steps(
        self, results: list[tuple[Any, float, bool, bool, dict[str, Any]]]
    ) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        """``(obs, reward, terminated, truncated, info)`` per env, batched over ``results``
        (all envs for ``step``, a partial batch for ``recv``)."""
        infos: dict[str, Any] = {}
        for row, (_, _, _, _, info) in enumerate(results):
            add_info(infos, info, row, len(results))
        return (
            self._batch([result[0] for result in results]),
            np.array([result[1] for result in results], dtype=np.float64),
            np.array([result[2] for result in results], dtype=np.bool_),
            np.array([result[3] for result in results], dtype=np.bool_),
            infos,
        )

    def _receive_all(self) -> list[Any]:
        """The workers' answers, flattened in env order; raises on any worker's error."""
        results: list[Any] = []
        errors: list[str] = []
        for w, conn in enumerate(self._conns):
            try:
                ok, value = conn.recv()
            except EOFError:
                ok, value = False, f"worker {w} exited (pid {self._processes[w].pid})"
            if not ok:
                errors.append(f"worker {w}: {value}")
            elif value is not None:
                results.extend(value)
        if errors:
            self.close()
            raise EnvError("GroupedVectorEnv worker failed:\n" + "\n".join(errors))
        return results

    def __del__(self) -> None:
        if not getattr(self, "closed", True):
            self.close()


def add_info(
    vector_infos: dict[str, Any], env_info: dict[str, Any], index: int, num_envs: int
) -> dict[str, Any]:
    """Add one env's ``info`` to the batched infos of ``num_envs`` envs, in Gymnasium's convention.

    The arrays and ``_key`` masks are those of Gymnasium's vector envs (``SyncVectorEnv``): a
    number becomes an array of its type, an ndarray a stacked array, anything else an object
    array; ``final_obs`` an object array; a dict is batched key by key; ``_key[index]`` marks the
    envs that reported ``key``. (Gymnasium keeps this in a private method of ``VectorEnv``.)

    Returns:
        ``vector_infos``, updated in place.
    """
    for key, value in env_info.items():
        array: Any
        if key == "final_obs":
            array = vector_infos.get(key)
            if array is None:
                array = np.full(num_envs, fill_value=None, dtype=object)
            array[index] = value
        elif isinstance(value, dict):
            array = add_info(vector_infos.get(key, {}), value, index, num_envs)
        else:
            array = vector_infos.get(key)
            if array is None:
                if type(value) in (int, float, bool) or isinstance(value, np.number):
                    array = np.zeros(num_envs, dtype=type(value))
                elif isinstance(value, np.ndarray):
                    array = np.zeros((num_envs, *value.shape), dtype=value.dtype)
                else:
                    array = np.full(num_envs, fill_value=None, dtype=object)
            array[index] = value
        mask = vector_infos.get(f"_{key}")
        if mask is None:
            mask = np.zeros(num_envs, dtype=np.bool_)
        mask[index] = True
        vector_infos[key], vector_infos[f"_{key}"] = array, mask
    return vector_infos


def make_grouped_vec(
    env_id: str, num_envs: int, num_workers: int = 2, **kwargs: Any
) -> GroupedVectorEnv:
    """``num_envs`` copies of ``gym.make(env_id, **kwargs)`` in a :class:`GroupedVectorEnv`."""
    return GroupedVectorEnv([lambda: gym.make(env_id, **kwargs)] * num_envs, num_workers)
