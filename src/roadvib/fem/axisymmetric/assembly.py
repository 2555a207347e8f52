"""Axisymmetric elastodynamic matrices with scikit-fem: stiffness, lumped mass, damping.

Weak form (torsionless axisymmetry, displacement (u_r, u_z), coordinates x = r, y = z):

    K(u, v) = 2π ∫ [λ tr ε(u) tr ε(v) + 2G ε(u) : ε(v)] r dr dz,
    M(u, v) = 2π ∫ ρ u·v r dr dz,

with ε_rr = ∂u_r/∂r, ε_zz = ∂u_z/∂z, ε_θθ = u_r / r (the hoop strain) and
ε_rz = (∂u_r/∂z + ∂u_z/∂r) / 2. The 2π makes a nodal force on the axis the *total* force
P [N], so the static limit is Boussinesq P(1-ν)/(2πGr).

Elements: bilinear Q1 (``ElementVector(ElementQuad1())``), 2x2 Gauss points (the hoop term
is evaluated at r > 0 only), row-sum lumped mass for explicit stepping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from roadvib.fem.axisymmetric.mesh import AxisymmetricMesh

__all__ = ["AxisymmetricSystem", "assemble"]


@dataclass(frozen=True)
class AxisymmetricSystem:
    """Assembled matrices on the free degrees of freedom.

    Attributes
    ----------
    stiffness : scipy.sparse.csr_matrix
        Elastic stiffness K [N/m].
    damping_stiffness : scipy.sparse.csr_matrix or None
        Stiffness-proportional damping β K_e summed per element [N s/m]; None if all β = 0.
    mass : ndarray
        Lumped (diagonal) mass [kg].
    damping_mass : ndarray
        Diagonal mass-proportional damping α M_e summed per element [N s/m].
    consistent_mass : scipy.sparse.csr_matrix
        Consistent mass [kg] (used, averaged with the lumped one, by the Newmark scheme).
    free : ndarray of int
        Global dofs kept (u_r = 0 on the axis, u = 0 on the outer boundary removed).
    surface_uz : ndarray of int
        Positions in the free vector of u_z at the surface nodes, ordered by r.
    surface_r : ndarray
        Radii of those surface nodes [m].
    n_dofs : int
        Total number of dofs before constraints.
    """

    stiffness: sp.csr_matrix
    damping_stiffness: sp.csr_matrix | None
    mass: NDArray[np.float64]
    damping_mass: NDArray[np.float64]
    consistent_mass: sp.csr_matrix
    free: NDArray[np.intp]
    surface_uz: NDArray[np.intp]
    surface_r: NDArray[np.float64]
    n_dofs: int


def _forms() -> tuple[Any, Any]:
    # scikit-fem ships no type information: its forms (BilinearForm, an untyped decorator)
    # and the fields they see are Any to the checker
    from skfem import BilinearForm

    def strains(u: Any, r: Any) -> tuple[Any, Any, Any, Any]:
        grad = u.grad  # grad[i, j] = ∂u_i/∂x_j
        err = grad[0, 0]
        ezz = grad[1, 1]
        ett = u[0] / r
        erz = 0.5 * (grad[0, 1] + grad[1, 0])
        return err, ezz, ett, erz

    @BilinearForm  # type: ignore[untyped-decorator]  # scikit-fem is untyped
    def stiffness(u: Any, v: Any, w: Any) -> Any:
        r = w.x[0]
        eu = strains(u, r)
        ev = strains(v, r)
        tr_u = eu[0] + eu[1] + eu[2]
        tr_v = ev[0] + ev[1] + ev[2]
        inner = eu[0] * ev[0] + eu[1] * ev[1] + eu[2] * ev[2] + 2.0 * eu[3] * ev[3]
        return 2.0 * math.pi * (w.lam * tr_u * tr_v + 2.0 * w.mu * inner) * r

    @BilinearForm  # type: ignore[untyped-decorator]  # scikit-fem is untyped
    def mass(u: Any, v: Any, w: Any) -> Any:
        return 2.0 * math.pi * w.rho * (u[0] * v[0] + u[1] * v[1]) * w.x[0]

    return stiffness, mass


def assemble(
    mesh: AxisymmetricMesh,
    element_alpha: NDArray[np.float64],
    element_beta: NDArray[np.float64],
    *,
    fixed_outer: bool = True,
) -> AxisymmetricSystem:
    """Assemble K, lumped M and the Rayleigh damping parts on the free dofs.

    Parameters
    ----------
    mesh : AxisymmetricMesh
        The mesh with element materials.
    element_alpha : ndarray
        Mass-proportional damping coefficient α per element [1/s].
    element_beta : ndarray
        Stiffness-proportional damping coefficient β per element [s].
    fixed_outer : bool
        Clamp the outer side and bottom of the meshed region (always true in practice: the
        damping zone, or the plain fixed boundary, ends there).
    """
    from skfem import Basis, ElementQuad1, ElementVector

    m = mesh.skfem_mesh()
    basis = Basis(m, ElementVector(ElementQuad1()), intorder=2)
    nqp = basis.X.shape[-1]
    lam = np.array([mat.lame_lambda for mat in mesh.materials])[mesh.element_material]
    mu = np.array([mat.shear_modulus for mat in mesh.materials])[mesh.element_material]
    rho = np.array([mat.density for mat in mesh.materials])[mesh.element_material]

    def field(values: ArrayLike) -> NDArray[np.float64]:
        return np.repeat(np.asarray(values, dtype=float)[:, None], nqp, axis=1)

    stiffness_form, mass_form = _forms()
    K = stiffness_form.assemble(basis, lam=field(lam), mu=field(mu)).tocsr()
    M = mass_form.assemble(basis, rho=field(rho))
    mass = np.asarray(M.sum(axis=1)).ravel()
    damping_mass = np.zeros_like(mass)
    if np.any(element_alpha > 0):
        Ma = mass_form.assemble(basis, rho=field(rho * element_alpha))
        damping_mass = np.asarray(Ma.sum(axis=1)).ravel()
    Kb = None
    if np.all(element_beta == element_beta[0]) and element_beta[0] > 0:
        Kb = K * float(element_beta[0])  # uniform β: β K, no second assembly
    elif np.any(element_beta > 0):
        Kb = stiffness_form.assemble(
            basis, lam=field(lam * element_beta), mu=field(mu * element_beta)
        ).tocsr()

    # constraints: u_r = 0 on the axis; u = 0 on the outer side and bottom
    x = m.p
    ur = basis.nodal_dofs[0]
    uz = basis.nodal_dofs[1]
    tol = 1e-9 * max(mesh.r_nodes[-1], 1.0)
    on_axis = np.abs(x[0]) < tol
    fixed = [ur[on_axis]]
    if fixed_outer:
        outer = (np.abs(x[0] - mesh.r_nodes[-1]) < tol) | (np.abs(x[1] - mesh.z_nodes[0]) < tol)
        fixed += [ur[outer], uz[outer]]
    n_dofs = basis.N
    keep = np.ones(n_dofs, dtype=bool)
    keep[np.concatenate(fixed)] = False
    free = np.flatnonzero(keep)
    position = np.full(n_dofs, -1)
    position[free] = np.arange(free.size)

    surface = np.flatnonzero(np.abs(x[1]) < tol)
    surface = surface[np.argsort(x[0, surface])]
    surface_dofs = uz[surface]
    ok = keep[surface_dofs]
    K = K[free][:, free].tocsr()
    if Kb is not None:
        Kb = Kb[free][:, free].tocsr()
    return AxisymmetricSystem(
        stiffness=K,
        damping_stiffness=Kb,
        mass=mass[free],
        damping_mass=damping_mass[free],
        consistent_mass=M.tocsr()[free][:, free].tocsr(),
        free=free,
        surface_uz=position[surface_dofs[ok]],
        surface_r=x[0, surface[ok]],
        n_dofs=n_dofs,
    )
