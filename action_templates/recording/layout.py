"""The viewer's layout of a recording (a rerun blueprint), sent with the recording.

Left: the 3-D scene (``/world``: terrain, route, rover, arm, geophones, as built) above the
text log of the plan and the steps. Right: a tab per station with the mast camera's view of
its site, its spike depth and its forces, above the tilts read after each release. A
recording with no stations (the insertion experiment) shows every depth and force trace
instead. Every panel opens expanded, the time panel on ``sim_time``.
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

from .readback import TIMELINE


def station_tab(station: str) -> rrb.Vertical:
    """Return one station's tab: its mast camera view, spike depth and forces."""
    return rrb.Vertical(
        rrb.Spatial2DView(
            name=f"{station}: mast camera", origin=f"/world/mast_camera/{station}/image"
        ),
        rrb.TimeSeriesView(name=f"{station}: spike depth", origin=f"/insertion/{station}/depth"),
        rrb.TimeSeriesView(name=f"{station}: forces", origin=f"/insertion/{station}/force"),
        row_shares=[2, 2, 2],
        name=station,
    )


def blueprint(stations: Sequence[str] = ()) -> rrb.Blueprint:
    """Return the viewer's layout for a run with ``stations`` (a tab each, in order)."""
    if stations:
        plots: rrb.Container = rrb.Tabs(*(station_tab(s) for s in stations), name="stations")
    else:
        plots = rrb.Vertical(
            rrb.TimeSeriesView(name="spike depth", origin="/insertion/depth"),
            rrb.TimeSeriesView(name="forces", origin="/insertion/force"),
        )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(name="site", origin="/world"),
                rrb.TextLogView(name="plan and steps", origin="/log"),
                row_shares=[3, 1],
            ),
            rrb.Vertical(
                plots,
                rrb.TimeSeriesView(name="tilt after release", origin="/tilt"),
                row_shares=[3, 1],
            ),
            column_shares=[3, 2],
        ),
        rrb.BlueprintPanel(state="expanded"),
        rrb.SelectionPanel(state="expanded"),
        rrb.TimePanel(state="expanded", timeline=TIMELINE),
        collapse_panels=False,
    )
