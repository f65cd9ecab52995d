"""Export an as-built network as a StationXML inventory (ObsPy, the optional ``seismo`` extra).

Positions in the layout's local frame (m; x east, y north, z up) become latitude, longitude
and elevation about the layout's ``origin`` on a sphere of the body's mean radius (IAU:
Moon 1 737.4 km, Mars 3 389.5 km, Earth 6 371.0 km): φ = φ₀ + y / R, λ = λ₀ + x / (R cos φ₀),
h = h₀ + z — the small-offset (equirectangular) form, better than 1 mm over a few km.
StationXML knows only Earth; the body is named in the network's description and every
station's comments. One station a geophone, one vertical channel (``SHZ``, dip −90°) at the
spike's depth; the emplacement quality (tilt, depth, attempts, the simulator's truth) goes
into comments.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..errors import ExecutionError, InputError
from .network import NetworkRun

BODY_RADIUS_M = {"moon": 1_737_400.0, "mars": 3_389_500.0, "earth": 6_371_000.0}


def local_to_geographic(
    x_m: float, y_m: float, z_m: float, origin: dict[str, Any]
) -> tuple[float, float, float]:
    """Return (latitude °, longitude °, elevation m) of a local point about ``origin``."""
    radius = BODY_RADIUS_M[origin.get("body", "earth")]
    lat0 = math.radians(origin["lat_deg"])
    lat = origin["lat_deg"] + math.degrees(y_m / radius)
    lon = origin["lon_deg"] + math.degrees(x_m / (radius * math.cos(lat0)))
    return lat, lon, origin.get("elevation_m", 0.0) + z_m


def write_stationxml(run: NetworkRun, path: Path) -> Path:
    """Write the deployed stations of ``run`` to ``path``; raise if ObsPy is missing."""
    try:
        from obspy import UTCDateTime
        from obspy.core.inventory import Channel, Comment, Inventory, Network, Site, Station
    except ImportError:
        raise ExecutionError("StationXML needs ObsPy: pip install -e '.[seismo]'") from None
    layout = run.plan.layout
    origin = layout.origin
    if origin is None:
        raise InputError(layout.path, None, "origin", "--stationxml needs an origin in the layout")
    origin = {"body": layout.body, **origin}
    stations = []
    for s in run.stations.values():
        if s.as_built_xyz is None:
            continue
        lat, lon, elevation = local_to_geographic(*s.as_built_xyz, origin)
        depth = s.depth_m or 0.0
        comments = [
            Comment(
                f"body: {origin['body']}; local as-built x, y, z = "
                + ", ".join(f"{v:.4f}" for v in s.as_built_xyz)
                + " m"
            ),
            Comment(
                f"tilt {s.tilt_deg if s.tilt_deg is not None else float('nan'):.3f} deg "
                f"(IMU), depth {1000 * depth:.1f} mm, attempts {s.attempts}, "
                f"ok {s.ok}" + (f", failure: {s.failure}" if s.failure else "")
            ),
        ]
        if s.true_xyz is not None:
            comments.append(
                Comment(
                    "simulator truth x, y, z = " + ", ".join(f"{v:.4f}" for v in s.true_xyz) + " m"
                )
            )
        channel = Channel(
            code="SHZ",
            location_code="00",
            latitude=lat,
            longitude=lon,
            elevation=elevation,
            depth=depth,
            azimuth=0.0,
            dip=-90.0,
        )
        stations.append(
            Station(
                code=s.name,
                latitude=lat,
                longitude=lon,
                elevation=elevation,
                site=Site(name=f"{layout.name} {s.name} ({s.soil})"),
                channels=[channel],
                comments=comments,
                creation_date=UTCDateTime(0),
            )
        )
    code = "".join(ch for ch in layout.name.upper() if ch.isalnum())[:2] or "XX"
    network = Network(
        code=code,
        stations=stations,
        description=f"{layout.name} on the {layout.body}, as built by action-templates",
    )
    inventory = Inventory(networks=[network], source="action-templates")
    path.parent.mkdir(parents=True, exist_ok=True)
    inventory.write(str(path), format="STATIONXML")
    return path
