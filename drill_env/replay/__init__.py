"""Replay a real drilling log through an ROP observer (default: the paper's Kalman filter, eqs. 30–47).

``replay(log_path, mapping_path, out_dir)`` reads the log (:func:`drill_env.io.load_log`), finds the on-bottom
drilling segments (:mod:`drill_env.io.rigstate`: activity codes when the log has them, else depth/hook-load rules),
builds the filter's measurements and writes

* ``replay.csv``: one row per log sample: ``time_s``, ``on_bottom`` (0/1), ``segment`` (index, −1 off bottom),
  ``rig_state`` (:class:`~drill_env.io.RigState` value: 1 drilling, 2 reaming, 3 in slips, 4/5 trip in/out,
  6 circulating, 7 other, 0 unknown), ``md_measured_m``, ``md_corrected_m`` (eqs. 23–24: measured + ΔL_static +
  the observer's ΔL_dyn), ``dl_dyn_input_m`` (y2), ``dl_dyn_est_m``, ``rop_est_m_per_h``, ``rop_est_std_m_per_h``
  and, where the log has them, ``hole_depth_m`` and ``rop_log_m_per_h``;
* ``segments.csv``: one row per on-bottom segment with ``start_s``, ``end_s``, ``rop_est_mean_m_per_h`` (mean of
  the estimate over the segment), ``rop_hole_depth_m_per_h`` (hole-depth progress over the segment, or bit-depth
  progress when the log has no hole depth; ``progress_source`` says which) and ``rop_log_mean_m_per_h``;
* ``quality.json`` (the reader's :class:`~drill_env.io.QualityReport` plus the replay's own counts),
  ``summary.json`` (settings, runtime, KF-vs-progress agreement) and ``replay.png``.

Choices (each a field of :class:`ReplayOptions`, also accepted as a keyword of :func:`replay`):

* **Measurements.** y1 = MD̃ = MD_measured − MD_start + ΔL_static (eq. 35) with MD_measured the bit depth, or,
  when the log has only block position, the bit depth rebuilt from block travel while the string is out of the
  slips (hook load above block weight + margin, else the activity codes). ΔL_static is a constant
  (``dl_static_m``, default 0): over the minutes of a segment it does not change, and a constant cancels in MD̃.
  y2 = ΔL_dyn from eq. 22 with the fluctuating bit force only, ΔL_dyn = −(W − W_ref)·L/(E·A)
  (:func:`drill_env.physics.depth.dynamic_elongation_from_force`): W the WOB channel (or −hook load), W_ref its
  causal running mean over ``dyn_ref_window_s`` within the segment, L the bit depth, E·A of 5" drill pipe. A log
  without an absolute depth (or without WOB and hook load) gets y2 = 0, a pseudo-measurement "no dynamic
  elongation": with y2 missing the paper's model is not observable (rank 2: y1 only sees ROP + β_d, and the
  fast ΔL_dyn random walk absorbs most of the depth change, so ROP comes out far too low);
  ``dyn_elongation="nan"`` is offered for study only. A missing force sample inside a segment also gives 0.
* **Gating** (``gating="segments"``, default): the observer runs on each on-bottom segment, restarted at its
  first sample (MD̃ re-zeroed there, ROP prior 0 with the broad default P0); off-bottom rows get NaN
  estimates. ``gating="continuous"`` runs it through the whole log (restarted only at time gaps), y2 = 0 off
  bottom; the estimate then tracks bit speed while tripping.
* **Sampling.** The filter's Δt is the median sampling interval of the log (``dt_s`` overrides) and the samples
  are binned onto that regular grid (nearest slot; a slot with no sample is a prediction-only step, a second
  sample in one slot replaces the first); the counts are in ``quality.json``. Q is the paper's, given per
  0.01 s step and scaled by Δt / 0.01 s (a random walk's variance grows linearly with time, so the filter
  models the same process at the log's rate; the convention of ``drill_env.estimation.observers``); R is per
  sample and not scaled. ``q``/``r`` override them, ``scale_q_with_dt=False`` uses Q per log step as given.
* **Observers.** ``"kf"`` is the paper's filter (the registry's ``kf_paper`` model) run per chunk in one
  compiled call; every name of :data:`drill_env.estimation.observers.OBSERVERS` is built with ``make_observer``
  and stepped slot by slot (:mod:`drill_env.replay.observers`).

Layout: :class:`ReplayOptions` (:mod:`~drill_env.replay.options`) holds the settings, :func:`replay` /
:func:`replay_log` (:mod:`~drill_env.replay.pipeline`) run them, :mod:`~drill_env.replay.segments` and
:mod:`~drill_env.replay.writers` build and write the outputs, :func:`drill_env.render.replay.replay_figure` draws
the figure, :mod:`~drill_env.replay.cli` adds ``drill-env replay``.
"""

from drill_env.replay.cli import add_cli
from drill_env.replay.observers import KF_ALIAS, available_observers
from drill_env.replay.options import DYN_MODES, GATINGS, RIG_SOURCES, ReplayOptions
from drill_env.replay.pipeline import ReplayResult, replay, replay_log
from drill_env.replay.segments import SEGMENT_COLUMNS, agreement

__all__ = [
    "DYN_MODES",
    "GATINGS",
    "KF_ALIAS",
    "RIG_SOURCES",
    "SEGMENT_COLUMNS",
    "ReplayOptions",
    "ReplayResult",
    "add_cli",
    "agreement",
    "available_observers",
    "replay",
    "replay_log",
]
