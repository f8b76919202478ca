"""The k-omega SST closure (Menter 1994; OpenFOAM's kOmegaSST after Menter, Kuntz & Langtry 2003)
with wall functions; interFoam only (its defaults)."""

from ._closure import Closure, InterFoamModel, ras

CLOSURE = Closure(
    name="k_omega_sst",
    title="k-omega SST (Menter 1994)",
    interfoam=InterFoamModel(properties=ras("kOmegaSST"), fields="k_omega_sst", transported=("k", "omega")),
)
