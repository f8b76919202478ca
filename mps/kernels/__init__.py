"""Numba kernels of the MPS method: pure functions on flat arrays plus a neighbour list.

Conventions (see ``../shared/notes/mps-method.md``):
- particles are ordered fluid [0, n_fluid), wall [n_fluid, n_solve), dummy [n_solve, n);
- the neighbour list is CSR (``start``, ``nbr``, ``img``): neighbour ``nbr[k]`` of row ``i`` sits at
  ``pos[nbr[k]] + images[img[k]]``, so a periodic translation (seed eqs. (16)-(17)) is one more row of
  ``images``; without periodic boundaries ``images`` is ``[[0, 0]]`` and the kernels get ``img`` None
  (``weights.pair_offset`` then compiles them without the lookup); the operator kernels take the
  four as one tuple ``pairs = (images, start, nbr, img)``, and ``weights.pair_offset`` is the one
  place a pair's r_ij is formed; a kernel takes a tuple's arrays by index, never by unpacking
  (numba 0.68's parallel loops lose the writes through unpacked tuple elements);
- pair and matrix indices are unsigned (``nbr`` uint32, ``img`` uint8) and compared with unsigned
  bounds (``j < np.uint32(n_solve)``): numba indexes an unsigned integer without a wrap-around test,
  and the unsigned comparisons vectorise (25 % off the matrix product at 16k rows, measured);
- r_ij = r_j - r_i, w(r) = re/r - 1 for r < re (seed eq. (4)).

One module a part of the physics; the package re-exports them all (``K.name``)."""

from .cg import (  # noqa: F401
    SERIAL_VECTOR_ROWS,
    _additive_finish_serial,
    _additive_precondition_dot,
    _cg_direction_serial,
    _cg_step,
    _cg_step_coarse_residual,
    _coarse_correct,
    _pcg_update,
    _smooth,
    _two_level_precondition,
    _upper_product,
    cg_direction,
    coarse_matrix,
    csr_from_upper,
    csr_matvec,
    csr_upper,
    dot,
    lu_solve_csc,
    pcg_jacobi,
    pcg_two_level,
    symmetric_matvec_dot,
    upper_relative_residual,
    upper_rows,
)
from .collision import (  # noqa: F401
    _COLLISION_SLOTS,
    _collide_pair,
    _collision_candidates,
    collide,
)
from .density import (  # noqa: F401
    number_density,
    number_density_divergence,
    number_density_rate,
)
from .gradient import (  # noqa: F401
    _KEY_MAX,
    _correction_matrix,
    _order_key,
    pressure_gradient,
    pressure_gradient_cmps,
    pressure_gradient_shell,
    scalar_gradient,
)
from .motion import (  # noqa: F401
    advance,
    all_finite,
    apply_pressure_correction,
    max_speed2,
    periodic_wrap,
)
from .neighbours import (  # noqa: F401
    _cell_of,
    build_cells,
    max_displacement,
    shift_pair_images,
    verlet_list,
)
from .ppe import (  # noqa: F401
    DIRICHLET,
    INACTIVE,
    UNKNOWN,
    assemble_ppe,
    ppe_status,
)
from .probes import face_pressure, pressure_deviation  # noqa: F401
from .regularisation import (  # noqa: F401
    dynamic_stabilisation,
    shift_particles,
)
from .turbulence import (  # noqa: F401
    STRAIN_CORRECTED,
    STRAIN_CORRECTED_FLUID,
    STRAIN_MPS,
    _strain2,
    _strain2_of_gradient,
    _wall_function_nu_t,
    eddy_viscosity,
    eddy_viscous_acceleration,
    k_epsilon_advance,
    shepard_velocity,
    wall_function_eddy_viscosity,
)
from .viscosity import (  # noqa: F401
    scalar_laplacian,
    viscous_acceleration,
)
from .weights import (  # noqa: F401
    _PAIR_SUMS,
    _R_FLOOR,
    lattice_constants,
    weight,
    weight_r2,
)
