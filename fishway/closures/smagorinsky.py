"""Smagorinsky sub-particle-scale stress (Smagorinsky 1963; in MPS, Gotoh, Shibahara & Sakai
2001): nu_t = (Cs Delta)^2 |S|, |S| = sqrt(2 D:D), Delta = filter_width d0.  interFoam runs it as
its LES Smagorinsky model with the same nu_t (the same Cs and the same physical filter width)."""

from ._closure import Closure, InterFoamModel

CE = 1.048
"""OpenFOAM's default Ce of its Smagorinsky model (kept; Ck is set from the scene's Cs)."""


def openfoam_ck(cs: float, ce: float = CE) -> float:
    """Ck of OpenFOAM's Smagorinsky model that gives nu_t = (Cs Delta)^2 |S|.

    OpenFOAM: k = 2 Ck Delta^2 D:D / Ce and nu_t = Ck Delta sqrt(k) = Ck sqrt(Ck/Ce) Delta^2 |S|, so
    Cs^2 = Ck^1.5 / Ce^0.5 and Ck = Cs^(4/3) Ce^(1/3) (the defaults Ck 0.094, Ce 1.048 are Cs 0.168).
    """
    return cs ** (4.0 / 3.0) * ce ** (1.0 / 3.0)


def _properties(turbulence, d0: float, dx: float) -> dict:
    # cubeRootVol is dx here (the cells are dx cubes), so deltaCoeff = filter_width d0 / dx
    return {"simulationType": "LES", "LES": {
        "LESModel": "Smagorinsky",
        "turbulence": True,
        "printCoeffs": True,
        "delta": "cubeRootVol",
        "cubeRootVolCoeffs": {"deltaCoeff": turbulence.filter_width * d0 / dx},
        "SmagorinskyCoeffs": {"Ck": openfoam_ck(turbulence.smagorinsky), "Ce": CE},
    }}


CLOSURE = Closure(
    name="smagorinsky",
    title="Smagorinsky sub-particle-scale stress (Gotoh, Shibahara & Sakai 2001)",
    interfoam=InterFoamModel(properties=_properties, fields="smagorinsky"),
)
