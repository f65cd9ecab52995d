"""Export an as-built network as FDSN StationXML (ObsPy, the optional ``seismo`` extra).

Positions in the layout's local frame (m; x east, y north, z up) become latitude, longitude
and elevation about the layout's ``origin`` on a sphere of the body's mean radius (IAU:
Moon 1 737.4 km, Mars 3 389.5 km, Earth 6 371.0 km): φ = φ₀ + y / R, λ = λ₀ + x / (R cos φ₀),
h = h₀ + z — the small-offset (equirectangular) form, better than 1 mm over a few km;
longitudes are given in (−180°, 180°]. StationXML knows only Earth; the body is named in the
network's description and every station's comments.

One station a geophone, one vertical channel: its SEED code is the band code of the
sample rate for a short-period sensor, instrument ``P`` (geophone) and orientation ``Z``
(SEED Reference Manual, Appendix A), e.g. ``DPZ`` at 500 Hz. Station and channel Elevation
are the ground surface's at the station; the channel's Depth is the spike's (how far below
the surface its tip went). Start dates are the deployment's: the run's start time plus the
run's clock when the station was deployed. The Response has two stages: the geophone as a
velocity transducer, H(s) = S s² / (s² + 2 h ω₀ s + ω₀²) (two zeros at 0, poles
−h ω₀ ± i ω₀ √(1 − h²); S its sensitivity in V/(m/s)), normalised at twice its natural
frequency, and the digitiser's gain (counts/V); the values come from the geophone's
object-class file. The emplacement (tilt, depth, attempts, the simulator's truth) goes into
comments.

What can fail on the inputs is checked before the run: :func:`check_stationxml` builds the
network from the planned sites and validates it against the FDSN schema, so a layout whose
stations cannot be StationXML is refused before any simulation. The file is written
atomically.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import replace
from datetime import timedelta
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..extras import require
from ..files.outputs import replacing
from ..planning.planner import NetworkPlan
from ..soil.feme import SPIKE_LENGTH_M
from ..survey.sensor import GeophoneSensor
from .network import NetworkRun, StationOutcome, stations_of

BODY_RADIUS_M = {"moon": 1_737_400.0, "mars": 3_389_500.0, "earth": 6_371_000.0}
#: The geographic datum of latitudes and longitudes on each body's sphere: IAU 2015 codes
#: (body × 100: the sphere, planetocentric); StationXML's default WGS84 is Earth's.
BODY_DATUM = {"moon": "IAU_2015:30100", "mars": "IAU_2015:49900", "earth": "WGS84"}
#: The finest a position is given to, m (the report's 0.1 mm), and the precision of one
#: whose covariance is not known.
FINEST_M = 1e-4


def decimals_for(precision_m: float, metres_per_unit: float) -> int:
    """Return the fewest decimals d whose last digit, ``metres_per_unit`` · 10⁻ᵈ m, is no
    coarser than ``precision_m``: a value rounded to d decimals keeps what a position
    known to ``precision_m`` means and no more (on the Moon a degree is 30.3 km, so a
    position known to 5 mm takes 7 decimals; 1e-9° would be 0.03 mm)."""
    ratio = metres_per_unit / max(precision_m, FINEST_M)
    return max(0, math.ceil(math.log10(ratio) - 1e-9))


def position_sigma_m(covariance: Sequence[Sequence[float]] | None) -> float:
    """Return the 1 σ of a position along its best-known axis, m: the square root of the
    covariance's smaller eigenvalue (m²); :data:`FINEST_M` when none is known."""
    if covariance is None:
        return FINEST_M
    smallest = float(np.linalg.eigvalsh(np.asarray(covariance, dtype=float))[0])
    return max(math.sqrt(max(smallest, 0.0)), FINEST_M)


def normalised_longitude(lon_deg: float) -> float:
    """Return a longitude in (−180°, 180°]."""
    lon = math.remainder(lon_deg, 360.0)
    return 180.0 if lon == -180.0 else lon


def local_to_geographic(
    x_m: float, y_m: float, z_m: float, origin: dict[str, Any]
) -> tuple[float, float, float]:
    """Return (latitude °, longitude ° in (−180, 180], elevation m) of a local point."""
    radius = BODY_RADIUS_M[origin.get("body", "earth")]
    lat0 = math.radians(origin["lat_deg"])
    lat = origin["lat_deg"] + math.degrees(y_m / radius)
    lon = origin["lon_deg"] + math.degrees(x_m / (radius * math.cos(lat0)))
    return lat, normalised_longitude(lon), origin.get("elevation_m", 0.0) + z_m


def surface_xyz(station: StationOutcome) -> tuple[float, float, float]:
    """Return a built station's as-built x, y and the height of the ground above its spike's
    tip (tip z plus depth), m: where StationXML and SEG-Y place it."""
    assert station.as_built_xyz is not None, f"{station.name} was not built"
    x, y, tip_z = station.as_built_xyz
    return x, y, tip_z + (station.depth_m or 0.0)


def require_obspy(where: str = "--stationxml") -> None:
    """Raise :class:`~..errors.InputError` at ``where`` if ObsPy (the ``seismo`` extra) is
    not installed."""
    require("seismo", "StationXML and miniSEED", where)


def _response(sensor: GeophoneSensor) -> Any:
    """Return the ObsPy Response: geophone (M/S → V) then digitiser (V → COUNTS)."""
    from obspy.core.inventory.response import (
        CoefficientsTypeResponseStage,
        InstrumentSensitivity,
        PolesZerosResponseStage,
        Response,
    )

    f_n = sensor.normalization_frequency_hz
    geophone = PolesZerosResponseStage(
        stage_sequence_number=1,
        stage_gain=sensor.sensitivity_v_m_s,
        stage_gain_frequency=f_n,
        input_units="M/S",
        output_units="V",
        pz_transfer_function_type="LAPLACE (RADIANS/SECOND)",
        normalization_frequency=f_n,
        zeros=[0j, 0j],
        poles=sensor.poles,
        normalization_factor=sensor.normalization_factor(),
        input_units_description="velocity in meters per second",
        output_units_description="volts",
    )
    digitizer = CoefficientsTypeResponseStage(
        stage_sequence_number=2,
        stage_gain=sensor.digitizer_counts_per_v,
        stage_gain_frequency=f_n,
        input_units="V",
        output_units="COUNTS",
        cf_transfer_function_type="DIGITAL",
        numerator=[],
        denominator=[],
        decimation_input_sample_rate=sensor.sample_rate_hz,
        decimation_factor=1,
        decimation_offset=0,
        decimation_delay=0.0,
        decimation_correction=0.0,
    )
    sensitivity = InstrumentSensitivity(
        value=sensor.sensitivity_v_m_s * sensor.digitizer_counts_per_v,
        frequency=f_n,
        input_units="M/S",
        output_units="COUNTS",
    )
    return Response(instrument_sensitivity=sensitivity, response_stages=[geophone, digitizer])


def write_stationxml(run: NetworkRun, path: Path, sensor: GeophoneSensor) -> Path:
    """Write the deployed stations of ``run`` to ``path``; raise if ObsPy is missing."""
    inventory = _inventory(run, sensor)
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path) as temporary:
        inventory.write(str(temporary), format="STATIONXML", validate=True)
    return path


def check_stationxml(plan: NetworkPlan, sensor: GeophoneSensor) -> None:
    """Raise :class:`InputError` (naming the layout) unless the plan's stations, as if
    built at their sites to the spike's depth, make StationXML the FDSN schema accepts."""
    stations = {
        name: replace(
            s,
            as_built_xyz=(*s.site_xyz[:2], s.site_xyz[2] - SPIKE_LENGTH_M),
            depth_m=SPIKE_LENGTH_M,
            deployed_s=0.0,
        )
        for name, s in stations_of(plan).items()
    }
    buffer = io.BytesIO()
    try:  # ObsPy refuses some values (a latitude past a pole) as it builds the inventory
        _inventory(NetworkRun(plan, stations=stations), sensor).write(buffer, format="STATIONXML")
    except ValueError as exc:
        errors = (exc,)
    else:
        from obspy.io.stationxml.core import validate_stationxml

        buffer.seek(0)
        errors = validate_stationxml(buffer)[1]
    if errors:
        raise InputError(
            plan.layout.path,
            None,
            "origin",
            f"the stations would not make valid StationXML: {str(errors[0])[:200]}",
        )


def _inventory(run: NetworkRun, sensor: GeophoneSensor) -> Any:
    """Return the ObsPy Inventory of the deployed stations of ``run``."""
    require_obspy()
    from obspy import UTCDateTime
    from obspy.core.inventory import Channel, Comment, Equipment, Inventory, Network, Site, Station

    layout = run.plan.layout
    origin = layout.origin
    if origin is None:
        raise InputError(layout.path, None, "origin", "--stationxml needs an origin in the layout")
    origin = {"body": layout.body, **origin}
    start = UTCDateTime(run.start_time)
    codes = {r.name: r.code or r.name for r in layout.receivers}
    stations = []
    for s in run.stations.values():
        if s.as_built_xyz is None:
            continue
        depth = s.depth_m or 0.0
        lat, lon, elevation = local_to_geographic(*surface_xyz(s), origin)
        lat, lon, elevation = _rounded(lat, lon, elevation, s.covariance, origin)
        deployed = UTCDateTime(run.start_time + timedelta(seconds=s.deployed_s or 0.0))
        comments = [
            Comment(
                f"body: {origin['body']}; local as-built spike tip x, y, z = "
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
            code=sensor.channel_code,
            location_code="00",
            latitude=lat,
            longitude=lon,
            elevation=elevation,
            depth=round(depth, decimals_for(FINEST_M, 1.0)),
            azimuth=0.0,
            dip=-90.0,
            sample_rate=sensor.sample_rate_hz,
            start_date=deployed,
            sensor=Equipment(type="geophone", model=sensor.model),
            response=_response(sensor),
        )
        stations.append(
            Station(
                code=codes[s.name],
                latitude=lat,
                longitude=lon,
                elevation=elevation,
                site=Site(name=f"{layout.name} {s.name} ({s.soil})"),
                channels=[channel],
                comments=comments,
                start_date=deployed,
                creation_date=deployed,
            )
        )
    network = Network(
        code=layout.network_code,
        stations=stations,
        start_date=start,
        description=f"{layout.name} on {layout.body_name}, as built by action-templates",
    )
    return Inventory(networks=[network], source="action-templates")


def _rounded(
    lat_deg: float,
    lon_deg: float,
    elevation_m: float,
    covariance: Sequence[Sequence[float]] | None,
    origin: dict[str, Any],
) -> tuple[Any, Any, float]:
    """Return latitude and longitude (°, with their 1 σ as the uncertainty and the body's
    datum) and elevation (m) rounded to the position's precision (:func:`decimals_for`;
    the body's sphere: a degree of latitude is R π / 180, of longitude R cos φ π / 180)."""
    from obspy.core.inventory.util import Latitude, Longitude

    radius = BODY_RADIUS_M[origin["body"]]
    sigma = position_sigma_m(covariance)
    per_degree = radius * math.pi / 180.0
    per_lon_degree = max(per_degree * math.cos(math.radians(lat_deg)), FINEST_M)
    datum = BODY_DATUM[origin["body"]]
    digits = decimals_for(sigma, per_degree), decimals_for(sigma, per_lon_degree)
    errors: list[float | None] = [None, None]
    if covariance is not None:  # σ north for the latitude, east for the longitude, °
        north, east = math.sqrt(covariance[1][1]), math.sqrt(covariance[0][0])
        errors = [float(f"{north / per_degree:.2g}"), float(f"{east / per_lon_degree:.2g}")]
    lat, lon = (
        kind(round(value, d), lower_uncertainty=e, upper_uncertainty=e, datum=datum)
        for kind, value, d, e in zip(
            (Latitude, Longitude), (lat_deg, lon_deg), digits, errors, strict=True
        )
    )
    return lat, lon, round(elevation_m, decimals_for(sigma, 1.0))
