"""Engine errors, mapped onto the documented pjreport exit codes."""
from __future__ import annotations

from pjreport.errors import InputError, NumericalError


class DEMBlowUpError(NumericalError):
    """The DEM integration blew up (exit code 5).

    Raised when a monitored quantity leaves its bound: the total kinetic energy is
    non-finite or above ``ke_bound``, or a contact overlap exceeds ``overlap_bound``
    times the smaller radius.  The message names the quantity, the bound and the step.
    """

    def __init__(self, quantity: str, value: float, bound: float, step: int):
        self.quantity = quantity
        self.value = value
        self.bound = bound
        self.step = step
        super().__init__(
            f"DEM blow-up at step {step}: {quantity} = {value:.6g} exceeds the bound {bound:.6g}",
            hint="reduce the timestep (see Simulation.critical_timestep()) or check stiffness/mass inputs",
        )


class DEMInputError(InputError):
    """Invalid input to the DEM engine (exit code 3)."""


__all__ = ["DEMBlowUpError", "DEMInputError"]
