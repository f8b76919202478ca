"""The RNG k-epsilon closure (Yakhot et al. 1992): the standard model's variant whose extra
epsilon source reduces nu_t in strongly strained flow; interFoam only (OpenFOAM's RNGkEpsilon,
its defaults)."""

from ._closure import Closure, InterFoamModel, ras

CLOSURE = Closure(
    name="rng_k_epsilon",
    title="RNG k-epsilon (Yakhot et al. 1992)",
    interfoam=InterFoamModel(properties=ras("RNGkEpsilon"), fields="k_epsilon", transported=("k", "epsilon")),
)
