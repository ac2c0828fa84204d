"""Strip charts of an episode (depth, true vs estimated ROP, WOB and surface torque, RPM and bit speed) for
``render()`` and the demo.

``rgb_array`` frames are drawn incrementally, so that a frame costs a few milliseconds whatever the episode length
(``benchmarks/bench_render.py``; a full figure build per frame, the former way, cost 0.3–0.6 s):

* the figure (axes, ticks, labels, legends) is laid out once and drawn into a cached *background* only when the
  data leave the axis limits: the time axis starts at 60 s and doubles, a value axis grows to the data range plus
  25 % on each side, so a 1,800-step episode redraws it a few dozen times;
* the solid traces and the bit-speed band are drawn onto a cached *trace layer*, each frame adding only the
  segment of its new step;
* the dashed and dotted traces (corrected MD, setpoints) are drawn whole on top (a dash pattern cut into one-step
  segments would look solid), the legend boxes pasted over them, and the Agg buffer copied out.

``human`` mode draws the same layout into a pyplot window (a full redraw per step).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

CHANNELS = (
    "time_s",
    "bit_depth_true_m",
    "md_corrected_m",
    "rop_true_m_per_h",
    "rop_est_m_per_h",
    "wob_true_kn",
    "surface_torque_true_knm",
    "bit_speed_min_rpm",
    "bit_speed_max_rpm",
    "bit_speed_mean_rpm",
    "rpm_setpoint",
    "wob_setpoint_kn",
)

# value axes: (panel, channels that share its y-limits, smallest span shown)
_Y_GROUPS: tuple[tuple[str, tuple[str, ...], float], ...] = (
    ("depth", ("bit_depth_true_m", "md_corrected_m"), 2.0),
    ("rop", ("rop_true_m_per_h", "rop_est_m_per_h"), 20.0),
    ("wob", ("wob_true_kn", "wob_setpoint_kn"), 10.0),
    ("torque", ("surface_torque_true_knm",), 2.0),
    ("rpm", ("bit_speed_min_rpm", "bit_speed_max_rpm", "bit_speed_mean_rpm", "rpm_setpoint"), 20.0),
)
_T0_SPAN_S = 60.0  # first time window [s]; doubled whenever the episode runs past it
_MARGIN = 0.25  # head room added on each side when a value axis grows
_BAND_COLOR = "#a5c9e1"  # C0 at alpha 0.4 over white, opaque: band segments can overlap without seams


def _finite_range(*arrays: np.ndarray) -> tuple[float, float] | None:
    lo, hi = np.inf, -np.inf
    for a in arrays:
        f = a[np.isfinite(a)]
        if f.size:
            lo, hi = min(lo, float(f.min())), max(hi, float(f.max()))
    return (lo, hi) if lo <= hi else None


class _Layout:
    """The four panels, their traces and legends on one matplotlib figure, and the axis-limit policy."""

    def __init__(self, fig: Any, animated: bool) -> None:
        self.fig = fig
        fig.subplots_adjust(left=0.085, right=0.915, top=0.985, bottom=0.07, hspace=0.12)
        ax = fig.subplots(4, 1, sharex=True)
        self.axes = list(ax)
        tq = ax[2].twinx()
        self.ax_of = {"depth": ax[0], "rop": ax[1], "wob": ax[2], "torque": tq, "rpm": ax[3]}
        kw = {"animated": animated}
        # solid traces, in drawing order (the band before the mean bit speed it surrounds)
        self.solid = {
            "bit_depth_true_m": ax[0].plot([], [], label="true bit depth", **kw)[0],
            "rop_true_m_per_h": ax[1].plot([], [], color="0.6", lw=0.8, label="true", **kw)[0],
            "rop_est_m_per_h": ax[1].plot(
                [], [], color="C3", label="estimate (the paper's KF, kf_paper, by default)", **kw
            )[0],
            "wob_true_kn": ax[2].plot([], [], color="C2", label="WOB", **kw)[0],
            "surface_torque_true_knm": tq.plot([], [], color="C1", lw=0.8, label="surface torque", **kw)[0],
        }
        self.band = ax[3].fill_between([0.0, 1.0], [0.0, 0.0], [0.0, 0.0], color=_BAND_COLOR, lw=0,
                                       label="bit speed range", **kw)  # fmt: skip
        self.solid_after_band = {
            "bit_speed_mean_rpm": ax[3].plot([], [], color="C0", lw=0.8, label="bit speed (step mean)", **kw)[
                0
            ],
        }
        self.dashed = {
            "md_corrected_m": ax[0].plot([], [], "--", color="C1", label="corrected MD", **kw)[0],
            "wob_setpoint_kn": ax[2].plot([], [], color="C2", ls=":", lw=1.0, label="WOB setpoint", **kw)[0],
            "rpm_setpoint": ax[3].plot([], [], color="k", ls=":", lw=1.0, label="RPM setpoint", **kw)[0],
        }
        ax[0].set_ylabel("depth [m]")
        ax[1].set_ylabel("ROP [m/h]")
        ax[2].set_ylabel("WOB [kN]")
        tq.set_ylabel("torque [kN·m]")
        ax[3].set_ylabel("RPM [rpm]")
        ax[3].set_xlabel("time [s]")
        for a in ax:
            a.grid(alpha=0.3)
        h, lab = ax[2].get_legend_handles_labels()
        h2, lab2 = tq.get_legend_handles_labels()
        self.legends = [a.legend(loc="upper left", fontsize=7) for a in (ax[0], ax[1], ax[3])]
        self.legends.insert(2, ax[2].legend(h + h2, lab + lab2, loc="upper left", fontsize=7))
        for leg in self.legends:  # on top of the traces
            leg.set_animated(animated)
            leg.set_zorder(10)
        self.reset_limits()

    def reset_limits(self) -> None:
        """Back to the first time window (a new episode); the value axes refit on the next update."""
        self.xlim = (0.0, _T0_SPAN_S)
        self.ylim: dict[str, tuple[float, float]] = {g: (np.inf, -np.inf) for g, _, _ in _Y_GROUPS}
        self.axes[0].set_xlim(*self.xlim)

    def fit_limits(self, d: dict[str, np.ndarray]) -> bool:
        """Grow the limits to hold the data; True when they changed (the background must be redrawn)."""
        changed = False
        tr = _finite_range(d["time_s"])
        if tr is not None:
            x0, x1 = self.xlim
            if tr[0] < x0 or tr[1] > x1 or (tr[0] - x0) > 0.5 * (x1 - x0):  # or a rolling window moved on
                x0 = _T0_SPAN_S * float(np.floor(tr[0] / _T0_SPAN_S))
                span = _T0_SPAN_S
                while x0 + span < tr[1]:
                    span *= 2.0
                self.xlim, changed = (x0, x0 + span), True
        for g, keys, min_span in _Y_GROUPS:
            r = _finite_range(*(d[k] for k in keys))
            if r is None:
                continue
            lo, hi = self.ylim[g]
            if r[0] < lo or r[1] > hi:  # grow geometrically: a trend (the depth) costs few redraws
                span = max(
                    (1.0 + 2.0 * _MARGIN) * (r[1] - r[0]), min_span, 1.5 * (hi - lo) if lo < hi else 0.0
                )
                if r[1] > hi:  # leave the head room on the side the data went out
                    self.ylim[g] = (r[1] + _MARGIN * span - span, r[1] + _MARGIN * span)
                else:
                    self.ylim[g] = (r[0] - _MARGIN * span, r[0] - _MARGIN * span + span)
                if self.ylim[g][0] > r[0] or self.ylim[g][1] < r[1]:  # both sides out: centre it
                    mid = 0.5 * (r[0] + r[1])
                    self.ylim[g] = (mid - 0.5 * span, mid + 0.5 * span)
                changed = True
        if changed:
            self.axes[0].set_xlim(*self.xlim)
            for g, (lo, hi) in self.ylim.items():
                if lo < hi:  # else no data yet
                    self.ax_of[g].set_ylim(*((hi, lo) if g == "depth" else (lo, hi)))  # depth grows downwards
        return changed

    def set_solid(self, d: dict[str, np.ndarray], i0: int) -> None:
        """Solid traces and band from sample ``i0`` on."""
        t = d["time_s"][i0:]
        for k, ln in (self.solid | self.solid_after_band).items():
            ln.set_data(t, d[k][i0:])
        lo, hi = d["bit_speed_min_rpm"][i0:], d["bit_speed_max_rpm"][i0:]
        verts = np.concatenate([np.column_stack([t, lo]), np.column_stack([t[::-1], hi[::-1]])])
        verts = verts[np.isfinite(verts).all(axis=1)]
        self.band.set_verts([verts] if len(verts) >= 3 else [])

    def set_dashed(self, d: dict[str, np.ndarray]) -> None:
        for k, ln in self.dashed.items():
            ln.set_data(d["time_s"], d[k])

    def solid_artists(self) -> list[Any]:
        return [*self.solid.values(), self.band, *self.solid_after_band.values()]


class StripChart:
    """Keeps the last ``max_points`` steps of the charted ``info`` channels and draws them with matplotlib."""

    def __init__(self, max_points: int = 3600, size_px: tuple[int, int] = (960, 720)) -> None:
        self.max_points = max_points
        self.size_px = size_px
        self.data: dict[str, deque] = {k: deque(maxlen=max_points) for k in CHANNELS}
        self._appended = 0  # samples appended since clear() (more than len() once the window rolls)
        self._fig: Any = None  # the pyplot window of human mode
        self._human: _Layout | None = None
        self._agg: Any = None  # (canvas, layout) of rgb_array mode, built on the first frame
        self._background: Any = None  # Agg copy of the figure without traces
        self._traces: Any = None  # Agg copy of the background with the solid traces of samples < _drawn
        self._drawn = 0  # value of _appended when _traces was taken
        self._legends: list[Any] = []  # Agg copies of the legend boxes

    def clear(self) -> None:
        for d in self.data.values():
            d.clear()
        self._appended = 0
        for layout in (self._human, self._agg[1] if self._agg is not None else None):
            if layout is not None:
                layout.reset_limits()
        self._background = self._traces = None

    def append(self, info: dict[str, Any]) -> None:
        for k, d in self.data.items():
            d.append(float(info.get(k, np.nan)))
        self._appended += 1

    def _arrays(self) -> dict[str, np.ndarray]:
        return {k: np.fromiter(v, dtype=float, count=len(v)) for k, v in self.data.items()}

    def rgb_array(self) -> np.ndarray:
        """H×W×3 uint8 image of the charts (Agg canvas, no window); module docstring for how it is cached."""
        if self._agg is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            w, h = self.size_px
            fig = Figure(figsize=(w / 100, h / 100), dpi=100)
            self._agg = (FigureCanvasAgg(fig), _Layout(fig, animated=True))
            self._background = self._traces = None
        canvas, layout = self._agg
        d = self._arrays()
        n = len(d["time_s"])
        if layout.fit_limits(d) or self._background is None:
            canvas.draw()  # animated artists (traces, legends) are left out of a full draw
            self._background = canvas.copy_from_bbox(layout.fig.bbox)
            self._legends = []
            for leg in layout.legends:
                leg.axes.draw_artist(leg)
                self._legends.append(canvas.copy_from_bbox(leg.get_window_extent().expanded(1.02, 1.05)))
            self._traces = None
        dropped = self._appended - n  # samples that left a full rolling window
        if self._traces is None or self._drawn - 1 < dropped:  # (re)draw every solid trace
            canvas.restore_region(self._background)
            i0 = 0
        else:  # add the segments since the last frame, from the last sample drawn
            canvas.restore_region(self._traces)
            i0 = self._drawn - 1 - dropped
        if n - i0 >= 2 or (i0 == 0 and n):
            layout.set_solid(d, i0)
            for artist in layout.solid_artists():
                artist.axes.draw_artist(artist)
        self._traces = canvas.copy_from_bbox(layout.fig.bbox)
        self._drawn = self._appended
        layout.set_dashed(d)
        for ln in layout.dashed.values():
            ln.axes.draw_artist(ln)
        for region in self._legends:
            canvas.restore_region(region)
        rgba = np.asarray(canvas.buffer_rgba())
        frame = np.empty((*rgba.shape[:2], 3), dtype=np.uint8)
        for c in range(3):  # channel by channel: several times faster than copying the strided rgba[..., :3]
            frame[:, :, c] = rgba[:, :, c]
        return frame

    def show(self) -> None:
        """Draw into an interactive matplotlib window (needs a display)."""
        from drill_env.render.figures import pyplot

        plt = pyplot(interactive=True)
        if self._fig is None:
            plt.ion()
            w, h = self.size_px
            self._fig = plt.figure(figsize=(w / 100, h / 100))
            self._human = _Layout(self._fig, animated=False)
        assert self._human is not None
        d = self._arrays()
        self._human.fit_limits(d)
        self._human.set_solid(d, 0)
        self._human.set_dashed(d)
        self._fig.canvas.draw_idle()
        plt.pause(0.001)

    def close(self) -> None:
        if self._fig is not None:
            from drill_env.render.figures import pyplot

            pyplot(interactive=True).close(self._fig)
            self._fig = None
            self._human = None
        self._agg = None
        self._background = self._traces = None
