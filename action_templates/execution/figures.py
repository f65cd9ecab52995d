"""The figures of a deployment: the map of a run and the record section of its self-survey
(Matplotlib Figures, made without pyplot as every figure of :mod:`action_templates.plots`,
whose :func:`~action_templates.files.outputs.save_figure` writes them)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backend_bases import RendererBase
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Ellipse
from matplotlib.text import Text
from matplotlib.transforms import Bbox
from numpy.typing import NDArray

from ..planning.planner import LANDER
from ..robot.localisation import ellipse_95
from ..survey.refraction import TwoLayer
from .map_input import MapInput
from .network import NetworkRun, StationOutcome
from .shot_gathers import Gather

#: A label's candidate spot: its anchor (data xy), its offset from it (points), ha and va.
LabelSpot = tuple[tuple[float, float], tuple[float, float], str, str]

#: Where a label may go around its anchor, nearest first: offset (points) and alignment.
LABEL_SPOTS = tuple(
    (ring * dx, ring * dy, ha, va)
    for ring in (1.0, 2.0, 3.5)
    for dx, dy, ha, va in (
        (6, 6, "left", "bottom"),
        (6, -6, "left", "top"),
        (-6, 6, "right", "bottom"),
        (-6, -6, "right", "top"),
        (0, 9, "center", "bottom"),
        (0, -9, "center", "top"),
        (9, 0, "left", "center"),
        (-9, 0, "right", "center"),
    )
)
#: Where along its leg (a fraction of its length) a leg's number may go, preferred first.
LEG_NUMBER_SPOTS = (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8, 0.1, 0.9)
LABEL_PAD_PX = 2.0  # the clearance kept around every label box, display pixels


def _overlap(a: Bbox, b: Bbox) -> float:
    """Return the area two display boxes share, px²."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(w, 0.0) * max(h, 0.0)


class _LabelPlacer:
    """Greedy label placement on a drawn axes: each label takes the first of its candidate
    spots whose box (display pixels) meets no box taken before it — markers and labels —
    and stays inside the axes, else the spot with the least overlap."""

    def __init__(self, ax: Axes, renderer: RendererBase) -> None:
        self.ax = ax
        self.renderer = renderer
        self.frame = ax.get_window_extent(renderer)
        self.taken: list[Bbox] = []

    def block(self, xy: Sequence[float], size_pt: float) -> None:
        """Keep labels off a marker of ``size_pt`` points at data point ``xy``."""
        x, y = self.ax.transData.transform(xy[:2])
        half = 0.5 * size_pt * self.ax.figure.dpi / 72.0
        self.taken.append(Bbox.from_extents(x - half, y - half, x + half, y + half))

    def place(self, text: str, spots: Sequence[LabelSpot], **style: Any) -> Text:
        """Add ``text`` at the best of ``spots`` — (data xy, offset points, ha, va) — and
        return it."""
        best: tuple[float, Text, Bbox] | None = None
        for xy, offset, ha, va in spots:
            label = self.ax.annotate(
                text, xy, xytext=offset, textcoords="offset points", ha=ha, va=va, **style
            )
            box = label.get_window_extent(self.renderer).padded(LABEL_PAD_PX)
            outside = box.width * box.height - _overlap(box, self.frame)
            cost = outside + sum(_overlap(box, other) for other in self.taken)
            if best is None or cost < best[0]:
                if best is not None:
                    best[1].remove()
                best = (cost, label, box)
            else:
                label.remove()
            if cost == 0.0:
                break
        assert best is not None, "a label needs at least one spot"
        self.taken.append(best[2])
        return best[1]


def _along(path: Sequence[Sequence[float]], fraction: float) -> tuple[float, float]:
    """Return the point ``fraction`` of the way along a polyline (m)."""
    points = np.asarray(path, dtype=float).reshape(-1, 2)
    steps = np.hypot(*np.diff(points, axis=0).T)
    reach = np.concatenate([[0.0], np.cumsum(steps)])
    at = fraction * reach[-1]
    return float(np.interp(at, reach, points[:, 0])), float(np.interp(at, reach, points[:, 1]))


def plot_network_map(run: NetworkRun | MapInput) -> Figure:
    """Return a map of a run (m, x east, y north): terrain heights, crater rims, rocks, the
    lander, sources and their lines to the receivers, the route's legs numbered and coloured
    in order (a return to refill at the lander dashed and ringed), planned and as-built
    stations with their 95 % ellipses and true positions (both enlarged), labels placed so
    that none overlaps another or a marker."""
    drawn = run if isinstance(run, MapInput) else MapInput.of(run)
    terrain = drawn.terrain
    aspect = drawn.size_m[1] / drawn.size_m[0]
    width = 11.0 if aspect < 0.5 else 9.0
    fig = Figure(figsize=(width, max(3.2, min(9.0, width * aspect + 2.0))), layout="compressed")
    renderer = FigureCanvasAgg(fig).get_renderer()  # type: ignore[no-untyped-call]
    ax = fig.subplots()
    extent = (terrain.x[0], terrain.x[-1], terrain.y[0], terrain.y[-1])
    image = ax.imshow(terrain.heights.T, origin="lower", extent=extent, cmap="gray", alpha=0.8)
    fig.colorbar(image, ax=ax, label="height [m]", shrink=0.7, aspect=30, pad=0.01)
    for crater in terrain.craters:
        ax.add_patch(Circle(crater.center, crater.radius_m, fill=False, ls=":", ec="0.15", lw=0.8))
    for rock in terrain.rocks:
        ax.add_patch(Circle(rock.center, rock.radius_m, color="saddlebrown", alpha=0.7))
    stations = drawn.stations
    for source in drawn.sources:
        for station in stations:
            end = station.as_built_xyz or station.site_xyz
            ax.plot(*zip(source.position, end[:2], strict=True), ":", color="tab:red", lw=0.7)
    colors = colormaps["plasma"](np.linspace(0.0, 0.8, max(len(drawn.legs), 2)))
    refills = [i for i, leg in enumerate(drawn.legs) if leg.end == LANDER]
    for i, leg in enumerate(drawn.legs):
        xs, ys = zip(*leg.path, strict=True)
        ax.plot(xs, ys, "--" if i in refills else "-", color=colors[i], lw=1.6)
    for i in refills:
        ax.plot(*drawn.lander, "o", ms=18, mfc="none", mec=colors[i], mew=2.0)
    ax.plot(*drawn.lander, "s", color="black", ms=9)
    for source in drawn.sources:
        ax.plot(*source.position, "*", color="tab:red", ms=14, mec="white", mew=0.6)

    # The 95 % ellipses are millimetres on a map of metres: drawn enlarged, the same for all.
    majors = [ellipse_95(np.array(s.covariance))[0] for s in stations if s.covariance]
    span = max(terrain.x[-1] - terrain.x[0], terrain.y[-1] - terrain.y[0])
    scale = 0.03 * span / max(majors) if majors and max(majors) > 0 else 1.0
    for station in stations:
        ax.plot(*station.planned_xyz[:2], "o", mfc="none", mec="tab:orange", ms=10)
        if station.as_built_xyz is None and not station.ok:  # failed before it was placed
            ax.plot(*station.site_xyz[:2], "D", mfc="none", mec="tab:red", ms=9, mew=2)
        if station.as_built_xyz is not None:
            color = "tab:green" if station.ok and not station.undetected else "tab:red"
            ax.plot(*station.as_built_xyz[:2], "x", color=color, ms=9, mew=2)
            if station.covariance is not None:
                major, minor, angle = ellipse_95(np.array(station.covariance))
                ax.add_patch(
                    Ellipse(
                        station.as_built_xyz[:2],
                        2 * scale * major,
                        2 * scale * minor,
                        angle=math.degrees(angle),
                        fill=False,
                        color=color,
                        lw=1.0,
                    )
                )
        if station.true_xyz is not None and station.as_built_xyz is not None:
            true = np.array(station.as_built_xyz[:2]) + scale * (
                np.array(station.true_xyz[:2]) - np.array(station.as_built_xyz[:2])
            )
            ax.plot(*true, ".", color="black", ms=5)
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_title(
        f"{drawn.name}: {sum(s.ok for s in stations)} of {len(stations)} stations deployed"
    )
    ax.set_aspect("equal")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    handles = _map_legend(stations, scale, colors[len(drawn.legs) // 2], bool(refills))
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=math.ceil(len(handles) / 2 if aspect < 0.5 else len(handles) / 3),
        fontsize=8,
    )
    fig.draw_without_rendering()  # the layout settles; the labels go on the final axes
    fig.set_layout_engine("none")
    _label_map(ax, renderer, drawn, colors)
    return fig


def _label_map(
    ax: Axes, renderer: RendererBase, drawn: MapInput, colors: NDArray[np.float64]
) -> None:
    """Number the legs and name the sources and stations, no label on another or on a
    marker."""
    placer = _LabelPlacer(ax, renderer)
    placer.block(drawn.lander, 10)
    for source in drawn.sources:
        placer.block(source.position, 14)
    for station in drawn.stations:
        placer.block(station.planned_xyz, 10)
        if station.as_built_xyz is not None:
            placer.block(station.as_built_xyz, 9)
    for i, leg in enumerate(drawn.legs):
        spots: list[LabelSpot] = [
            (_along(leg.path, f), (0, 0), "center", "center") for f in LEG_NUMBER_SPOTS
        ]
        placer.place(
            str(i + 1),
            spots,
            fontsize=7,
            fontweight="bold",
            color="white",
            bbox={"boxstyle": "circle,pad=0.2", "fc": colors[i], "ec": "white", "lw": 0.6},
        )
    halo = {"boxstyle": "round,pad=0.1", "fc": "white", "alpha": 0.75, "lw": 0}
    for source in drawn.sources:
        spots = [(source.position, (dx, dy), ha, va) for dx, dy, ha, va in LABEL_SPOTS]
        placer.place(source.name, spots, fontsize=9, color="darkred", bbox=halo)
    for station in drawn.stations:
        anchor = station.planned_xyz[:2]
        spots = [(anchor, (dx, dy), ha, va) for dx, dy, ha, va in LABEL_SPOTS]
        placer.place(station.name, spots, fontsize=9, bbox=halo)


def _map_legend(
    stations: Sequence[StationOutcome], scale: float, route_color: NDArray[np.float64], refill: bool
) -> list[Line2D]:
    """Return the map's legend entries: every kind of thing it draws."""

    def mark(label: str, marker: str = "none", ls: str = "none", **style: Any) -> Line2D:
        return Line2D([], [], marker=marker, ls=ls, label=label, **style)

    handles = [
        mark("lander", "s", color="black", ms=8),
        mark("source", "*", color="tab:red", ms=11),
        mark("source–receiver line", ls=":", color="tab:red"),
        mark("rock", "o", color="saddlebrown", alpha=0.7, ms=7),
        mark("crater (rim dotted)", "o", mfc="none", mec="0.15", ms=9),
        mark("route leg (number: its order)", ls="-", color=route_color, lw=1.6),
    ]
    if refill:
        handles.append(
            mark("back to the lander to refill", "o", ls="--", color=route_color, mfc="none", ms=9)
        )
    handles.append(mark("planned", "o", mfc="none", mec="tab:orange", ms=8))
    built = [s for s in stations if s.as_built_xyz is not None]
    if any(s.ok and not s.undetected for s in built):
        handles.append(mark("as built (ok)", "x", color="tab:green", mew=2))
    if any(not s.ok or s.undetected for s in built):
        handles.append(mark("as built (failed)", "x", color="tab:red", mew=2))
    if any(s.as_built_xyz is None and not s.ok for s in stations):
        handles.append(mark("failed, not placed", "D", mfc="none", mec="tab:red", mew=2))
    if any(s.covariance is not None for s in built):
        handles.append(mark(f"95 % ellipse, × {scale:.0f}", "o", mfc="none", mec="0.2", ms=8))
    if any(s.true_xyz is not None for s in built):
        handles.append(mark(f"true position, offset × {scale:.0f}", ".", color="black"))
    return handles


def plot_record_section(
    gathers: Sequence[Gather], layer: TwoLayer | None, title: str, v1_m_s: float | None = None
) -> Figure:
    """Return a record section of shot gathers: every trace (its mean before the shot
    taken off, scaled to its own peak) at its distance from its shot (m, across) against
    the time after the shot (s, down), coloured by station; each pick as a black tick; and
    the fitted layer's travel-time branches, the direct wave x / v₁ and the head wave
    x / v₂ + tᵢ from the critical distance on (:class:`~.survey.refraction.TwoLayer`); with
    no layer, the direct wave alone where ``v1_m_s`` (m/s) is given."""
    fig = Figure(figsize=(12, 6.5))
    ax = fig.subplots()
    traces = [(abs(t.offset_m), t, g) for g in gathers for t in g.traces]
    distances = np.unique([d for d, _, _ in traces]) if traces else np.array([1.0])
    span = max(float(distances[-1]), 1.0)
    gaps = np.diff(distances)
    gaps = gaps[gaps > 1e-3]
    width = max(0.45 * float(np.median(gaps)) if gaps.size else 0.05 * span, 0.005 * span)
    names = sorted({t.station for _, t, _ in traces})
    color = {name: colormaps["tab10"](i % 10) for i, name in enumerate(names)}
    end_s, picked, lines, colors, ticks = 0.0, [], [], [], []
    for distance, trace, gather in traces:
        data = trace.counts.astype(float)
        before = max(1, round(gather.pre_s / gather.interval_s))
        data -= data[:before].mean()
        peak = max(float(np.abs(data).max()), 1e-30)
        t = np.arange(data.size) * gather.interval_s - gather.pre_s
        end_s = max(end_s, float(t[-1]))
        lines.append(np.column_stack([distance + width * data / peak, t]))
        colors.append(color[trace.station])
        if trace.pick_s is not None:
            picked.append(trace.pick_s)
            ticks.append([(distance - width, trace.pick_s), (distance + width, trace.pick_s)])
    # One collection each for the traces and the picks (one artist, not one per trace).
    ax.add_collection(LineCollection(lines, colors=colors, linewidths=0.6), autolim=False)
    ax.add_collection(LineCollection(ticks, colors="k", linewidths=1.4), autolim=False)
    handles = [Line2D([], [], color=color[n], lw=1.2, label=n) for n in names]
    handles.append(Line2D([], [], color="k", lw=1.4, label="first-arrival pick"))
    x = np.linspace(0.0, 1.05 * span, 400)
    if layer is None and v1_m_s is not None:  # the head wave unresolved: the direct one only
        (direct,) = ax.plot(x, x / v1_m_s, "--", color="tab:red", lw=1.3)
        direct.set_label(f"direct wave x / v₁ (fit: v₁ = {v1_m_s:.0f} m/s; v₂, h unresolved)")
        handles.append(direct)
    if layer is not None:
        v1, v2, h = layer.v1_m_s, layer.v2_m_s, layer.thickness_m
        (direct,) = ax.plot(x, layer.direct_s(x), "--", color="tab:red", lw=1.3)
        (head,) = ax.plot(x, layer.head_s(x), "-.", color="tab:blue", lw=1.3)
        direct.set_label(f"direct wave x / v₁ (fit: v₁ = {v1:.0f} m/s)")
        head.set_label(f"head wave x / v₂ + tᵢ (fit: v₂ = {v2:.0f} m/s, h = {h:.1f} m)")
        handles += [direct, head]
    bottom = min(end_s, 1.5 * max(picked) + 0.05) if picked else end_s
    ax.set_ylim(bottom, -min((g.pre_s for g in gathers), default=0.0) / 3)
    ax.set_xlim(-2 * width, 1.05 * span + 2 * width)
    ax.axhline(0.0, color="0.5", lw=0.6, ls=":")
    ax.set_xlabel("distance from the shot [m]")
    ax.set_ylabel("time after the shot [s]")
    ax.set_title(title)
    ax.grid(True, alpha=0.25)
    ax.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig


#: The figures a deployment writes, by the name :mod:`.figure_worker` asks for them by.
FIGURES = {"map": plot_network_map, "record_section": plot_record_section}
