"""The shipped controllers' kinds (:mod:`.registry`), and building a controller by name."""

from __future__ import annotations

from ..soil.tabulated import TabulatedForce
from .feed_forward import AdaptiveFeedForward, SoilFeedForward
from .impedance import STEP_KERNEL, ImpedanceController, ImpedanceGains
from .registry import Controller, ControllerError, ControllerInputs, ControllerKind, controller_kind
from .state import Vector
from .state_space import FUSED_KERNEL, StateSpaceController


def _state_space(inputs: ControllerInputs) -> StateSpaceController:
    """The stiff tracking controller; of the gains it takes the null-space spring only."""
    if inputs.gains is None:
        return StateSpaceController(inputs.posture)
    return StateSpaceController(
        inputs.posture,
        nullspace_stiffness_nm_rad=inputs.gains.nullspace_stiffness_nm_rad,
        nullspace_damping_nms_rad=inputs.gains.nullspace_damping_nms_rad,
    )


def _impedance(inputs: ControllerInputs) -> ImpedanceController:
    """Eq. 1 without a feed-forward."""
    return ImpedanceController(inputs.posture, inputs.gains or ImpedanceGains())


def _soil_law(inputs: ControllerInputs) -> TabulatedForce:
    if inputs.soil_law is None:
        raise ControllerError("a feed-forward controller needs a soil force law")
    return inputs.soil_law


def _impedance_ff(inputs: ControllerInputs) -> ImpedanceController:
    """Eq. 1 with the paper's feed-forward of eq. 7."""
    feed_forward = SoilFeedForward(_soil_law(inputs), inputs.surface_z)
    return ImpedanceController(inputs.posture, inputs.gains or ImpedanceGains(), feed_forward)


def _impedance_aff(inputs: ControllerInputs) -> ImpedanceController:
    """Eq. 1 with the adaptive feed-forward (its forgetting λ, unless the inputs set one)."""
    law = _soil_law(inputs)
    if inputs.forgetting is None:
        feed_forward = AdaptiveFeedForward(law, inputs.surface_z)
    else:
        feed_forward = AdaptiveFeedForward(law, inputs.surface_z, inputs.forgetting)
    return ImpedanceController(inputs.posture, inputs.gains or ImpedanceGains(), feed_forward)


STATE_SPACE = ControllerKind(_state_space, takes_stiffness=False, kernel=FUSED_KERNEL)
IMPEDANCE = ControllerKind(_impedance, kernel=STEP_KERNEL)
IMPEDANCE_FF = ControllerKind(_impedance_ff, takes_soil_law=True, kernel=STEP_KERNEL)
IMPEDANCE_AFF = ControllerKind(_impedance_aff, takes_soil_law=True, kernel=STEP_KERNEL)


def make_controller(
    name: str,
    posture: Vector,
    feed_forward_law: TabulatedForce | None,
    surface_z: float,
    gains: ImpedanceGains | None = None,
    forgetting: float | None = None,
) -> Controller:
    """Return the controller ``name`` (:func:`~.registry.controller_kind`); ``gains``
    default to the paper's, ``forgetting`` (the adaptive feed-forward's) to its own λ. The
    soil law goes only to a kind that takes one."""
    kind = controller_kind(name)
    law = feed_forward_law if kind.takes_soil_law else None
    return kind.build(ControllerInputs(posture, surface_z, gains, law, forgetting))
