"""Typed events a run emits; observers (recorders, progress displays) subscribe to them.

An observer is any callable taking one event; it tells the kinds apart by type. The logic
never calls an observer's own methods, so a recording or a display can be added or left
out without changing what a run does.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .results import StepResult


@dataclass(frozen=True)
class PlanReady:
    """A plan is about to run: its step names, and the plan object itself (a network's
    plan carries its terrain, places and route)."""

    time_s: float
    steps: tuple[str, ...]
    plan: Any = None


@dataclass(frozen=True)
class StepStarted:
    """Step ``index`` (``action``, of template ``template``) begins."""

    time_s: float
    index: int
    action: str
    template: str


@dataclass(frozen=True)
class StepFinished:
    """Step ``index`` ended with ``result``; ``snapshot`` is where the arm's links and the
    geophones then were (world, m)."""

    time_s: float
    index: int
    result: StepResult
    snapshot: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Samples:
    """The 1 kHz signals a step sampled, decimated to ``rate_hz``: ``time_s`` of the run and
    signals of the same length (SI, unit in each name)."""

    time_s: float
    index: int
    rate_hz: float
    series: Mapping[str, Any]


@dataclass(frozen=True)
class StationDone:
    """A station of a network is finished, well or not; ``station`` is its outcome."""

    time_s: float
    station: Any


@dataclass(frozen=True)
class RunDone:
    """The run is over."""

    time_s: float
    ok: bool
    error: str = ""


Event = PlanReady | StepStarted | StepFinished | Samples | StationDone | RunDone
Observer = Callable[[Event], None]


def emit(observers: Sequence[Observer], event: Event) -> None:
    """Tell every observer of ``event``."""
    for observer in observers:
        observer(event)
