"""The standard k-epsilon closure (Launder & Spalding 1974) with log-law wall functions:
nu_t = C_mu k^2 / epsilon; the constants and wall-function values are OpenFOAM v1912's kEpsilon
and epsilonWallFunction defaults, so both solvers run one model."""

from ._closure import Closure, InterFoamModel, ras

C_MU, C1, C2, SIGMA_K, SIGMA_EPS = 0.09, 1.44, 1.92, 1.0, 1.3
"""The standard constants (OpenFOAM's kEpsilon defaults)."""
KAPPA, E_LOG, Y_PLUS_LAM = 0.41, 9.8, 11.53
"""von Karman's kappa, the log law's E and the laminar/log switch y+ of OpenFOAM's wall functions."""
K_INITIAL, EPS_INITIAL = 1.0e-4, 1.6e-5
"""m^2/s^2, m^2/s^3: the seed values of a pool at rest (eps = C_mu^0.75 k^1.5 / 0.01 m); the
interFoam case's k and epsilon files hold the same."""

CLOSURE = Closure(
    name="k_epsilon",
    title="standard k-epsilon (Launder & Spalding 1974), log-law wall functions",
    interfoam=InterFoamModel(properties=ras("kEpsilon"), fields="k_epsilon", transported=("k", "epsilon")),
)
