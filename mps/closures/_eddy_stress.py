"""The stress sweep both MPS closures share."""

from __future__ import annotations

from .._effect import BaseEffect


class EddyStress(BaseEffect):
    """What both MPS closures share: div((nu + nu_t) grad u) in one sweep
    (``K.eddy_viscous_acceleration``).  Where the scene declares viscosity too, the Simulation
    folds its molecular nu into that sweep (``fold_viscosity``) instead of running the viscosity
    kernel as well: the same sum, one neighbour loop fewer per step."""

    molecular_nu = 0.0
    absorbs_viscosity = True
    needs_neighbours = True

    def fold_viscosity(self, nu: float) -> None:
        self.molecular_nu = float(nu)

    def _folded(self) -> str:
        return f"; viscosity nu = {self.molecular_nu:g} m^2/s in the same stress sweep" if self.molecular_nu else ""
