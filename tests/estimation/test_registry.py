"""The observer registry finds its observers: every Observer subclass of the package that sets ``name``."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import pytest

from drill_env.estimation.observers import OBSERVERS, make_observer, registry
from drill_env.estimation.observers.base import Observer
from drill_env.estimation.observers.kinematic import RawDifferentiator


def test_the_registry_holds_the_leaderboards_observers_in_its_order() -> None:
    assert OBSERVERS[: len(registry._ORDER)] == registry._ORDER
    assert make_observer("raw_diff_md", 0.01).corrected is False  # a variant's fixed keyword arguments
    assert make_observer("kf_tuned", 0.01).name == "kf_tuned"
    with pytest.raises(ValueError, match="fixed for observer 'raw_diff_md'"):
        make_observer("raw_diff_md", 0.01, corrected=True)


def test_a_new_observer_class_of_the_package_is_found(monkeypatch: pytest.MonkeyPatch) -> None:
    """One class in a module of the package (here made in place) is registered under its name and variants."""

    class Hold(RawDifferentiator):
        name = "hold_test"
        description = "a test observer"
        variants: ClassVar[dict[str, str]] = {"hold_test_md": "the same on measured depth"}
        fixed: ClassVar[dict[str, dict[str, Any]]] = {"hold_test_md": {"corrected": False}}

    Hold.__module__ = "drill_env.estimation.observers.hold_test"
    found = registry._discover()
    new = [n for n in found if n not in registry._ORDER]  # after the known ones, alphabetically
    assert (
        new == sorted(new)
        and {"hold_test", "hold_test_md"} <= set(new)
        and list(found)[: len(registry._ORDER)] == list(registry._ORDER)
    )
    assert found["hold_test_md"][0] is Hold and dict(found["hold_test_md"][1]) == {"corrected": False}

    class Elsewhere(Observer):  # outside the package: not registered
        name = "elsewhere_test"

    assert "elsewhere_test" not in registry._discover()
    assert np.isfinite(Hold(0.01).step(np.array([0.0, 0.0]))).all()
