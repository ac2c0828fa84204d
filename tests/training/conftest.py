"""Ray fixtures for the training tests: a local Ray and a two-node cluster that wait for start-up instead of
failing (a loaded machine starts Ray's processes slowly: each start-up is retried, never a test's assertions)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest


@pytest.fixture(scope="module")
def local_ray() -> Iterator[Any]:
    """A local Ray with 2 CPUs for the module (workers import drill_env at start), shut down after."""
    ray = pytest.importorskip("ray", reason="needs ray (extra `ray`: pip install -e '.[ray]')")
    from drill_env.parallel import connect_ray

    assert not ray.is_initialized()
    connect_ray("local", num_cpus=2)  # start-up retried on a start-up timeout
    yield ray
    ray.shutdown()


def start_cluster(n_nodes: int = 2, cpus_per_node: int = 1, timeout_s: float = 600.0) -> Any:
    """A ``ray.cluster_utils.Cluster`` of ``n_nodes`` nodes, all registered; a node that fails to start (Ray's
    fixed 30 s for a raylet to register, too short under load) is retried, the whole cluster at most 3 times."""
    from ray.cluster_utils import Cluster

    from drill_env.parallel import start_with_retries

    holder: dict[str, Any] = {}

    def start() -> Any:
        holder["c"] = Cluster(
            initialize_head=True, head_node_args={"num_cpus": cpus_per_node, "include_dashboard": False}
        )
        for _ in range(n_nodes - 1):
            holder["c"].add_node(num_cpus=cpus_per_node)
        holder["c"].wait_for_nodes(timeout=timeout_s)
        return holder["c"]

    def cleanup() -> None:
        c = holder.pop("c", None)
        if c is not None:
            c.shutdown()

    return start_with_retries(start, cleanup)


@pytest.fixture()
def two_node_cluster() -> Iterator[Any]:
    """Two Ray nodes of one CPU each (so two env runners land on different nodes), shut down after."""
    pytest.importorskip("ray", reason="needs ray (extra `ray`: pip install -e '.[ray]')")
    cluster = start_cluster(2, cpus_per_node=1)
    yield cluster
    cluster.shutdown()
