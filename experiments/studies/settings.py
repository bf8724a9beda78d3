"""A study's settings: one TOML file in the study's home, read into frozen values.

rl-baselines3-zoo keeps one hyper-parameter file per algorithm, keyed by env ID; a study here
keeps one settings file beside its code (``compare/settings.toml``,
``generalization/settings.toml``, ``twins/settings.toml``): plain data, with the measurements
that chose each value as comments beside it. A task's spec (``envs.registry.TaskSpec``) says only
what the task is; what a study spends on it is the study's, in a table keyed by the task's name.

This module reads a file (:func:`read_settings`), turns a table into a frozen dataclass whose
fields are its keys (:func:`settings_value`: an unknown key, a missing one or a value of the
wrong type is an error naming the file and the table) and checks that the keys of a per-task
table name registered tasks (:func:`task_table`).
"""

from __future__ import annotations

import dataclasses
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from envs.registry import task_names
from experiments.studies.errors import StudyError

T = TypeVar("T")


def read_settings(path: Path) -> dict[str, Any]:
    """The tables of the settings file ``path``.

    Raises:
        StudyError: the file cannot be read or is not TOML (the message names it and the line).
    """
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise StudyError(f"{path}: cannot read the study's settings ({error.strerror})") from None
    except tomllib.TOMLDecodeError as error:
        raise StudyError(f"{path}: not a settings file ({error})") from None


def settings_value(cls: type[T], table: Mapping[str, Any], where: str, **given: Any) -> T:
    """The frozen dataclass ``cls`` with the table's keys as its fields (TOML arrays become
    tuples) and ``given`` (fields the table does not hold, e.g. its own name).

    Raises:
        StudyError: a key that is not a field, a field without a default that is missing, or a
            value whose type is not the field's; the message names ``where``.
    """
    if not isinstance(table, Mapping):
        raise StudyError(f"{where}: expected a table, got {table!r}")
    hints = typing.get_type_hints(cls)
    fields = {field.name: field for field in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(table) - set(fields))
    if unknown:
        raise StudyError(f"{where}: unknown key {unknown[0]!r} (keys: {', '.join(fields)})")
    values = {key: _tuples(value) for key, value in table.items()}
    for key, value in values.items():
        if not _matches(value, hints[key]):
            raise StudyError(f"{where}: {key} = {value!r} is not of type {_type_name(hints[key])}")
    missing = [
        name
        for name, field in fields.items()
        if name not in values
        and name not in given
        and field.default is dataclasses.MISSING
        and field.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise StudyError(f"{where}: missing key {missing[0]!r}")
    return cls(**given, **values)


def task_table(table: Any, where: str) -> dict[str, Any]:
    """A table keyed by task name, every key a registered task's (``envs.registry``).

    Raises:
        StudyError: not a table, or a key that names no registered task.
    """
    if not isinstance(table, Mapping):
        raise StudyError(f"{where}: expected a table keyed by task, got {table!r}")
    known = task_names()
    for name in table:
        if name not in known:
            raise StudyError(f"{where}: {name!r} is not a task (tasks: {', '.join(known)})")
    return dict(table)


def _tuples(value: Any) -> Any:
    """TOML arrays as tuples (the values are frozen), inline tables kept."""
    if isinstance(value, list):
        return tuple(_tuples(item) for item in value)
    return value


def _matches(value: Any, hint: Any) -> bool:
    """Whether ``value`` (as read from TOML) has the annotated type ``hint``."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return True
    if origin in (typing.Union, types.UnionType):
        return any(_matches(value, arg) for arg in args)
    if hint is type(None):
        return value is None
    if origin is tuple:
        element = args[0] if args else Any
        return isinstance(value, tuple) and all(_matches(item, element) for item in value)
    if origin is not None and issubclass(origin, Mapping):
        return isinstance(value, Mapping)
    if hint is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, hint) if isinstance(hint, type) else True


def _type_name(hint: Any) -> str:
    return getattr(hint, "__name__", None) or str(hint).replace("typing.", "")
