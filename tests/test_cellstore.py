"""drill_env.cellstore and run_cells(store=...): keys change with every setting, finished cells are stored at once
and reused, a damaged or undescribable cell is recomputed."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from drill_env.cellstore import CellStore, canonical, cell_key, file_digest
from drill_env.parallel import run_cells


@dataclasses.dataclass(frozen=True)
class Cfg:
    duration_s: float
    seeds: tuple[int, ...]
    table: np.ndarray | None = None


def square(x: int) -> int:
    return x * x


class Boom(RuntimeError):
    pass


def test_keys_differ_for_every_changed_setting() -> None:
    base = Cfg(60.0, (1, 2))
    k = cell_key(square, base)
    assert k == cell_key(square, Cfg(60.0, (1, 2)))  # stable across equal objects
    assert k != cell_key(square, Cfg(60.000000001, (1, 2)))  # exact floats
    assert k != cell_key(square, Cfg(60.0, (1, 3)))
    assert k != cell_key(square, base, salt="other grid")
    assert k != cell_key(run_cells, base)  # another function
    big = np.zeros(5000)
    k1 = cell_key(square, Cfg(1.0, (), big))
    big2 = big.copy()
    big2[2500] = 1e-300  # beyond what a truncated repr would show
    assert k1 != cell_key(square, Cfg(1.0, (), big2))
    assert canonical({"b": 1, "a": 2}) == canonical({"a": 2, "b": 1})
    assert canonical(1) != canonical(1.0) != canonical("1.0")


def test_undescribable_cells_have_no_key() -> None:
    class Opaque:
        pass

    assert cell_key(square, (1, Opaque())) is None
    assert cell_key(square, (1, lambda x: x)) is None
    factor = 2
    assert cell_key(square, (1, lambda x: x * factor)) is None
    assert cell_key(square, (1, square)) != cell_key(square, (1, flaky_square))  # module functions: by name


CALLS: list[int] = []
CRASH_AT: list[int] = []


def flaky_square(x: int) -> int:
    """square, but raises (a "kill") once CRASH_AT[0] cells have been computed."""
    if CRASH_AT and len(CALLS) == CRASH_AT[0]:
        raise Boom
    CALLS.append(x)
    return x * x


def test_a_grid_killed_mid_way_computes_only_the_missing_cells(tmp_path: Path) -> None:
    cells = list(range(6))
    CALLS.clear()
    CRASH_AT[:] = [4]
    with pytest.raises(Boom):
        run_cells(flaky_square, cells, store=CellStore(tmp_path / "cells"))
    assert CALLS == [0, 1, 2, 3] and len(list((tmp_path / "cells").glob("*.pkl"))) == 4
    CALLS.clear()
    CRASH_AT.clear()
    store = CellStore(tmp_path / "cells")
    seen: list[int] = []
    assert run_cells(flaky_square, cells, store=store, on_result=lambda i, r: seen.append(i)) == [
        c * c for c in cells
    ]
    assert CALLS == [4, 5] and (store.reused, store.computed) == (4, 2) and sorted(seen) == cells
    CALLS.clear()  # another function never sees these cells
    other = CellStore(tmp_path / "cells")
    run_cells(square, cells, store=other)
    assert other.reused == 0


def test_only_missing_cells_are_computed(tmp_path: Path) -> None:
    counted: list[int] = []
    store = CellStore(tmp_path)
    assert run_cells(square, [1, 2, 3], store=store) == [1, 4, 9]
    assert (store.reused, store.computed) == (0, 3)
    (next(tmp_path.glob("*.pkl"))).write_bytes(b"damaged")  # one stored cell damaged
    store = CellStore(tmp_path)
    assert run_cells(square, [1, 2, 3, 4], store=store, on_result=lambda i, r: counted.append(i)) == [
        1,
        4,
        9,
        16,
    ]
    assert (store.reused, store.computed) == (2, 2) and len(store.unreadable) == 1
    assert sorted(counted) == [0, 1, 2, 3]
    assert "2 of 4 cells reused" in store.summary(4)
    fresh = CellStore(tmp_path, reuse=False)
    run_cells(square, [1, 2], store=fresh)
    assert (fresh.reused, fresh.computed) == (0, 2)
    assert not list(tmp_path.glob("*.tmp"))


def test_file_digest_follows_the_content(tmp_path: Path) -> None:
    f = tmp_path / "model.zip"
    f.write_bytes(b"a")
    d1 = file_digest(f, tmp_path / "absent.pkl")
    f.write_bytes(b"b")
    assert file_digest(f, tmp_path / "absent.pkl") != d1
    (tmp_path / "absent.pkl").write_bytes(b"")
    assert file_digest(f, tmp_path / "absent.pkl") != file_digest(f, tmp_path / "nothing.pkl")


def test_a_killed_writers_half_written_cell_is_removed_when_the_store_opens(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """kill -9 mid-write leaves the writer's PID-tagged temporary; the next run's store removes it (a live
    writer's temporary is left alone) and never reads it as a cell."""
    import os
    import subprocess
    import sys

    from drill_env.cellstore import CellStore

    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    pid = int(dead.stdout)
    folder = tmp_path / "cells"
    folder.mkdir()
    stale = folder / f".abc.pkl.{pid}.xyz12345.tmp"
    stale.write_bytes(b"half a pickle")
    live = folder / f".def.pkl.{os.getpid()}.xyz12345.tmp"
    live.write_bytes(b"being written")
    store = CellStore(folder)
    assert not stale.exists() and live.exists()
    assert store.stale_removed == [stale.name]
