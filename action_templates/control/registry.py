"""The insertion controllers, by name: the shipped ones and those installed packages add.

A controller is anything of the :class:`Controller` shape: the 1 kHz loop
(:meth:`~..robot.loop.MotionLoop.follow`) calls its ``command`` with the arm's state and the
desired tool pose at every step and applies the joint torques it returns. A
:class:`ControllerKind` says how one is built from :class:`ControllerInputs` and what it
takes. The names are looked up in two places, in this order:

1. the shipped kinds (:data:`SHIPPED`: ``state_space``, ``impedance``, ``impedance_ff``,
   ``impedance_aff``, in :mod:`.factory`);
2. the kinds installed packages register in the entry-point group :data:`ENTRY_POINT_GROUP`,
   each under its entry point's name, its value a :class:`ControllerKind`::

       [project.entry-points."action_templates.controllers"]
       pd_stiff = "mypackage.pd:KIND"

A name is known to ``experiment --controllers``, ``campaign --controllers``, a layout's
``controller`` and the ``insert`` template's ``controller`` parameter alike; a package's
module is imported only when its controller is built or asked about. A registered name that
is also a shipped one is the shipped controller. Listing the names imports nothing (the
command line lists them at start).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from importlib.metadata import entry_points
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:  # the kernels import numba: listing names must not
    from ..soil.tabulated import TabulatedForce
    from .ahead import StepKernel
    from .impedance import ImpedanceGains
    from .state import CartesianTarget, ControlOutput, RobotState, Vector

ENTRY_POINT_GROUP = "action_templates.controllers"
#: The shipped controllers: name → ``module:attribute`` of their :class:`ControllerKind`.
SHIPPED = {
    "state_space": "action_templates.control.factory:STATE_SPACE",
    "impedance": "action_templates.control.factory:IMPEDANCE",
    "impedance_ff": "action_templates.control.factory:IMPEDANCE_FF",
    "impedance_aff": "action_templates.control.factory:IMPEDANCE_AFF",
}


class Controller(Protocol):
    """What the 1 kHz loop drives the arm with.

    A controller may also offer ``compiled_step(dt)`` returning a
    :class:`~.state.CompiledStep` (or None): the loop then steps it, when no stop test runs
    between the state and the command, in one compiled call with the arm's state instead
    of calling :meth:`command` (the shipped ones do; the same numbers)."""

    @property
    def name(self) -> str:
        """Return the controller's name (as the metrics and traces show it)."""
        ...

    def reset(self) -> None:
        """Forget what earlier steps left (integrals, estimates) before a new motion."""
        ...

    def command(self, state: RobotState, target: CartesianTarget, dt: float) -> ControlOutput:
        """Return the joint torques (N·m) for one control step of ``dt`` seconds towards
        ``target``, with the vertical feed-forward and spring forces behind them (N)."""
        ...


@dataclass(frozen=True)
class ControllerInputs:
    """What a controller is built from, where the spike starts its insertion.

    ``posture`` (rad) is the arm's posture the null space holds; ``surface_z`` (m, world)
    the surface the tip stands on; ``gains`` the robot file's impedance gains (None: the
    paper's); ``soil_law`` the feed-forward's soil model (given only to a kind that
    ``takes_soil_law``); ``forgetting`` the adaptive feed-forward's λ (None: its own).
    """

    posture: Vector
    surface_z: float
    gains: ImpedanceGains | None = None
    soil_law: TabulatedForce | None = None
    forgetting: float | None = None


@dataclass(frozen=True)
class ControllerKind:
    """How to build the controller of one name, and what it takes.

    ``takes_soil_law``: it needs the soil's force law for a feed-forward (the experiment and
    a deployment hand it one); ``takes_stiffness``: the impedance stiffness ``gains`` set
    acts on it (a stiffness sweep runs it once per K_z; else once); ``kernel``: its compiled
    step kernel, which a first deployment compiles in a second process while it plans
    (:func:`~.ahead.compile_ahead`; None: none compiled ahead).
    """

    build: Callable[[ControllerInputs], Controller]
    takes_soil_law: bool = False
    takes_stiffness: bool = True
    kernel: StepKernel | None = None


class ControllerError(ValueError):
    """A controller name that is not known, or a registered one that cannot be loaded; the
    message says why in one line (naming the known controllers)."""


@cache
def registered_controllers() -> dict[str, str]:
    """Return the controllers installed packages register: name → ``module:attribute``
    (read once per process: a scan of the installed distributions takes some 35 ms)."""
    found = {ep.name: ep.value.strip() for ep in entry_points(group=ENTRY_POINT_GROUP)}
    return {name: value for name, value in found.items() if name not in SHIPPED}


def controller_names() -> tuple[str, ...]:
    """Return every known controller's name: the shipped ones, then the registered ones."""
    return (*SHIPPED, *sorted(registered_controllers()))


def known_controllers() -> str:
    """Return the known controllers' names as a list for a message."""
    return ", ".join(controller_names())


def controller_kind(name: str) -> ControllerKind:
    """Return the kind of controller ``name``; raise :class:`ControllerError` when it is
    not known or cannot be loaded."""
    where = SHIPPED.get(name) or registered_controllers().get(name)
    if where is None:
        raise ControllerError(f"unknown controller {name!r} (known: {known_controllers()})")
    return _load(name, where)


@cache
def _load(name: str, where: str) -> ControllerKind:
    """Import the :class:`ControllerKind` at ``where`` (``module:attribute``)."""
    module_name, _, attribute = where.partition(":")
    origin = "" if name in SHIPPED else f"entry point {name!r} ({ENTRY_POINT_GROUP}): "
    try:
        kind = getattr(importlib.import_module(module_name), attribute)
    except (Exception, SystemExit) as exc:  # a plugin's own code may raise anything
        message = f"{origin}cannot load {where!r}: {type(exc).__name__}: {exc}"
        raise ControllerError(message) from None
    if not isinstance(kind, ControllerKind):
        raise ControllerError(f"{origin}{where} is a {type(kind).__name__}, not a ControllerKind")
    return kind
