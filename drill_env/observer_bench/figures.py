"""The last step of every observer-benchmark figure: laid out, written atomically, closed, its name noted."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from drill_env.atomicio import savefig

__all__ = ["save_figure"]


def save_figure(fig: Any, folder: Path, name: str, written: list[str], *, tight: bool = True) -> None:
    """``fig`` as ``folder/name`` (110 dpi; ``tight``: ``tight_layout`` first), closed, ``name`` appended to
    ``written``."""
    from drill_env.render.figures import plt_close

    if tight:
        fig.tight_layout()
    savefig(fig, folder / name, dpi=110)
    plt_close(fig)
    written.append(name)
