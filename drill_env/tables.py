"""Declared once: the rows of a table (name, unit, meaning, the stage that writes it, NaN policy) and what is
generated from them — index constants and numpy record dtypes (the docs' tables: drill_env.docgen).

The tables themselves live beside the code that writes them: sensor channels in
:data:`drill_env.sensing.channels.CHANNEL_TABLE`, reward and cost terms in :data:`drill_env.envs.rewards.REWARD_TABLE`
and :data:`~drill_env.envs.rewards.COST_TABLE`, observation rows in :data:`drill_env.envs.observation.OBS_TABLE`,
``info`` fields in :data:`drill_env.envs.info.INFO_TABLE`.

Compiled code reads rows by name through :func:`index`: a named tuple of column numbers, which numba folds into
constants (``row[CH.hookload_n]`` costs what ``row[1]`` does), or through a record of :func:`record_dtype`
(``f.rop_true_m_per_h``). numpy only: every layer may import this module.
"""

from __future__ import annotations

import dataclasses
from collections import namedtuple
from collections.abc import Iterable, Sequence
from typing import Any, NamedTuple

import numpy as np


class Field(NamedTuple):
    """One row of a table.

    Attributes:
        name: the key (an identifier, with its unit in it where it has one: ``rop_true_m_per_h``).
        unit: the unit as printed (``m/h``, ``kN·m``, ``-``).
        meaning: one line for a reader.
        stage: the function (or step stage) that writes it.
        nan: what a missing value becomes (``never NaN``, ``NaN when …``, ``0 when …``).
        dtype: the numpy type of its record field (``f8``, ``i8``, ``?``).
        reading: a sensor channel's field in an observer's measurement (the channel table only; empty for the
            other tables and for the truth that is not sensed), in ``reading_unit``: reading = SI value ×
            ``reading_scale``.
    """

    name: str
    unit: str
    meaning: str
    stage: str
    nan: str = "never NaN"
    dtype: str = "f8"
    reading: str = ""
    reading_unit: str = ""
    reading_scale: float = 1.0


def names(table: Iterable[Any]) -> tuple[str, ...]:
    """The names of a table's rows, in order."""
    return tuple(r.name for r in table)


def index(table: Sequence[Any], type_name: str) -> Any:
    """A named tuple ``type_name`` of the row numbers by name: ``index(T, "Ch").hookload_n == 1``.

    Raises:
        ValueError: two rows share a name, or a name is not an identifier.
    """
    keys = names(table)
    bad = [k for k in keys if not k.isidentifier()]
    if bad or len(set(keys)) != len(keys):
        raise ValueError(f"table {type_name}: row names must be distinct identifiers, got {keys}")
    return namedtuple(type_name, keys)(*range(len(keys)))


def record_dtype(table: Iterable[Any]) -> np.dtype:
    """The aligned numpy record dtype of a table's rows (field name and type of each row)."""
    return np.dtype([(r.name, r.dtype) for r in table], align=True)


def dataclass_dtype(cls: type, skip: Iterable[str] = ()) -> np.dtype:
    """The record dtype of a frozen parameter dataclass's numeric fields (floats ``f8``, ints ``i8``, bools ``?``),
    in declaration order; for compiled code that reads the parameters by name (``cfg.rewards.vibration``)."""
    kinds = {"float": "f8", "int": "i8", "bool": "?"}
    out = []
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        kind = kinds.get(str(f.type).split("|")[0].strip())
        if kind is None:
            raise ValueError(f"dataclass_dtype: {cls.__name__}.{f.name} of type {f.type} is not numeric")
        out.append((f.name, kind))
    return np.dtype(out, align=True)


def fill_from(record: Any, obj: Any) -> None:
    """Write every field of ``record`` (a numpy record) from the attribute of ``obj`` with the same name."""
    for name in record.dtype.names:
        record[name] = getattr(obj, name)
