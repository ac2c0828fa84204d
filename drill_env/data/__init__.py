"""Small public drilling logs shipped with the package, so examples and tests run without downloads.

=============== ==================================================================================== ==========
name            what                                                                                 licence
=============== ==================================================================================== ==========
``pdc_sample1`` 5,200 rows (about 87 min at 1 Hz, drilling and connections) of the SPE DSATS sample   Apache-2.0
                ``SampleData1`` (ProjectDataClarity/SurfaceDerivedData) with its WITS rig states
=============== ==================================================================================== ==========

Each dataset is a folder ``drill_env/data/<name>/`` holding the data file(s), ``LICENSE`` and ``NOTICE`` (source
and the changes made). The larger logs (the full 50,000-row sample, Volve F-9 A) are not shipped; see README,
"Real drilling logs".

``python -m drill_env.data [NAME]`` (or ``drill-env data [NAME]``) prints the names or the path of a data file.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

__all__ = ["DATASETS", "folder", "names", "path"]

# name -> the file a reader opens (``drill_env.io.load_log(path(name), mapping=name)``)
DATASETS: dict[str, str] = {"pdc_sample1": "SampleData1.csv"}


def names() -> list[str]:
    """Names of the shipped datasets."""
    return sorted(DATASETS)


def folder(name: str) -> Path:
    """The folder of dataset ``name`` (data files, ``LICENSE``, ``NOTICE``)."""
    if name not in DATASETS:
        raise ValueError(f"unknown dataset {name!r}; shipped datasets: {', '.join(names())}")
    return Path(str(importlib.resources.files(__name__))) / name


def path(name: str) -> Path:
    """Path of the main data file of dataset ``name``, e.g. ``path("pdc_sample1")`` → ``…/SampleData1.csv``.

    Raises:
        ValueError: ``name`` is not a shipped dataset (the message lists them).
    """
    return folder(name) / DATASETS[name]
