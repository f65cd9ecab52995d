"""What a deployment's map draws of its run, as data that pickles (:mod:`.figure_worker`
draws it in another process; the run's plan holds closures, which do not)."""

from __future__ import annotations

from dataclasses import dataclass

from ..network.layout import Station
from ..network.terrain import Terrain
from ..planning.route import Leg
from .network import NetworkRun, StationOutcome


@dataclass(frozen=True)
class MapInput:
    """What :func:`.figures.plot_network_map` draws of a run: its name, terrain, lander,
    sources, legs and stations."""

    name: str
    #: The terrain's size, x and y (m).
    size_m: tuple[float, float]
    terrain: Terrain
    lander: tuple[float, float]
    sources: tuple[Station, ...]
    legs: tuple[Leg, ...]
    stations: tuple[StationOutcome, ...]

    @classmethod
    def of(cls, run: NetworkRun) -> MapInput:
        """Return what the map of ``run`` draws."""
        layout = run.plan.layout
        return cls(
            layout.name,
            layout.terrain.size_m,
            run.plan.terrain,
            layout.lander,
            layout.sources,
            run.plan.legs,
            tuple(run.stations.values()),
        )
