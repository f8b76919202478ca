"""The realizable k-epsilon closure (Shih et al. 1995): the standard model's variant with a
variable C_mu that limits the production where the strain is large (impinging and plunging jets,
where the standard one over-spreads); interFoam only (OpenFOAM's realizableKE, its defaults)."""

from ._closure import Closure, InterFoamModel, ras

CLOSURE = Closure(
    name="realizable_k_epsilon",
    title="realizable k-epsilon (Shih et al. 1995)",
    interfoam=InterFoamModel(properties=ras("realizableKE"), fields="k_epsilon", transported=("k", "epsilon")),
)
