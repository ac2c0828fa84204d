"""ROP models on real wells: the USROP paper's "train while drilling" protocol (``drill-env benchmark-rop``).

:func:`train_while_drilling` in :mod:`drill_env.ropbench.bench`; the command in :mod:`drill_env.ropbench.cli`.
"""

from drill_env.ropbench.bench import INCREMENT, MODELS, RopBenchResult, prepare, train_while_drilling

__all__ = ["INCREMENT", "MODELS", "RopBenchResult", "prepare", "train_while_drilling"]
