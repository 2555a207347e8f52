"""Linear vehicle models and the dynamic axle loads they press into the road.

The vehicle is rigid bodies, springs and dashpots (the paper's §2.1): a sprung body with
bounce (and pitch, for more than one axle) on suspensions, each axle an unsprung point mass on
a tyre spring. The road is rigid (the paper neglects vehicle–pavement coupling, since the
pavement is far stiffer and heavier than the vehicle) and is followed at a point under each
tyre.

Degrees of freedom, all vertical, up positive, measured from static equilibrium:
``q = [body bounce z_b, body pitch θ (nose up), axle hops z_1 ... z_n]``. A body point at
longitudinal coordinate ``a`` ahead of the centre of gravity moves by ``z_b + a θ``.

Tyres are springs with hysteretic damping ``k (1 + i n sgn ω)`` (the paper's "tyre hysteretic
factor" n), time convention e^{+iωt}, so the contact force has a real time signal. The
frequency-domain method uses it exactly; the time-domain method replaces it by the
equivalent viscous dashpot ``c = n k / ω_hop`` that dissipates the same energy per cycle at
the axle's wheel-hop frequency ``ω_hop = sqrt((k_tyre + k_suspension) / m_axle)``, where tyre
damping matters most.

Contact forces are total (static + dynamic), pressing down positive.

The models are pitch-plane models of the whole vehicle: each axle's mass, springs and
tyres are those of both its wheels, and its contact force is the axle's. A vehicle with a
``track_width`` presses that force into the road through two wheels, half each, on the wheel
lines ``lane_offset ± track_width / 2`` (:func:`roadvib.loads.on_wheel_lines`); with
``track_width = 0`` the axle load stays on one line, as in the paper.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import fft, integrate
from scipy import signal as sps

from roadvib import _checks
from roadvib.loads import MovingLoads, on_wheel_lines
from roadvib.profiles import Profile
from roadvib.vehicles import transfer_cache

# private shorthands of the types below (_Matrices: M, C, K, k_t, c_t, the axles' dofs)
_Floats = npt.NDArray[np.floating[Any]]
_F64 = npt.NDArray[np.float64]
_Matrices = tuple[_F64, _F64, _F64, _F64, _F64, npt.NDArray[np.intp]]

__all__ = [
    "CONTACT_TOLERANCE",
    "GRAVITY",
    "SETTLING_TOLERANCE",
    "Axle",
    "LiftOff",
    "Modes",
    "VehicleModel",
    "lift_off",
]

logger = logging.getLogger(__name__)

#: Standard gravity [m/s²].
GRAVITY = 9.80665

#: Residual amplitude of the slowest free vibration allowed at the edges of a computed pass
#: (relative to its initial amplitude); sets the flat lead-in and lead-out.
SETTLING_TOLERANCE = 1e-6
#: Smallest decay rate min(-Re λ) counted as damping, relative to max |λ| [-]: below it a
#: mode is undamped (round-off leaves |Re λ| ~ 1e-16 |λ| of either sign).
UNDAMPED_DECAY = 1e-9
#: A contact force below -CONTACT_TOLERANCE × the static axle load is a lift-off [-]; a
#: force that only touches zero within round-off is not.
CONTACT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Axle:
    """One axle with its suspension and tyres (both wheels: the whole axle).

    Parameters
    ----------
    position : float
        Distance behind the front axle [m] (front axle 0).
    mass : float
        Unsprung mass: axle, wheels, brakes [kg].
    suspension_stiffness : float
        Suspension springs of the axle, together [N/m].
    suspension_damping : float
        Suspension dashpots of the axle, together [N s/m], >= 0.
    tyre_stiffness : float
        Vertical stiffness of the axle's tyres, together [N/m].
    tyre_loss_factor : float
        Tyre hysteretic loss factor n [-]: complex stiffness k (1 + i n sgn ω).
    """

    position: float
    mass: float
    suspension_stiffness: float
    suspension_damping: float
    tyre_stiffness: float
    tyre_loss_factor: float = 0.0

    def __post_init__(self) -> None:
        _checks.non_negative("axle position", self.position, "m")
        _checks.positive("axle mass", self.mass, "kg")
        _checks.positive("suspension_stiffness", self.suspension_stiffness, "N/m")
        _checks.non_negative("suspension_damping", self.suspension_damping, "N s/m")
        _checks.positive("tyre_stiffness", self.tyre_stiffness, "N/m")
        _checks.in_range("tyre_loss_factor", self.tyre_loss_factor, 0.0, 1.0, "-")

    @property
    def wheel_hop_omega(self) -> float:
        """Wheel-hop angular frequency with the body held fixed, sqrt((k_t + k_s)/m) [rad/s]."""
        return math.sqrt((self.tyre_stiffness + self.suspension_stiffness) / self.mass)

    @property
    def equivalent_tyre_damping(self) -> float:
        """Viscous tyre damping n k_t / ω_hop used by the time-domain method [N s/m]."""
        return self.tyre_loss_factor * self.tyre_stiffness / self.wheel_hop_omega


@dataclass(frozen=True)
class Modes:
    """Natural modes of a vehicle (tyres as springs with their equivalent viscous damping).

    Attributes
    ----------
    frequency : ndarray
        Undamped natural frequency |λ|/2π of each under-damped mode [Hz], ascending.
    damping_ratio : ndarray
        Damping ratio -Re(λ)/|λ| [-].
    shapes : ndarray, shape (n_dof, n_modes)
        Complex mode shapes, normalised to unit largest component.
    dof_names : tuple of str
        Names of the degrees of freedom (rows of ``shapes``).
    energy_fraction : ndarray, shape (n_dof, n_modes)
        Share of each DOF in the mode's kinetic energy |φ_i|² M_ii / Σ [-]; it names the
        dominant motion without comparing metres with radians.
    """

    frequency: npt.NDArray[np.float64]
    damping_ratio: npt.NDArray[np.float64]
    shapes: npt.NDArray[np.complex128]
    dof_names: tuple[str, ...]
    energy_fraction: npt.NDArray[np.float64]

    def __str__(self) -> str:
        rows = [f"{'mode':>4}  {'f [Hz]':>8}  {'zeta [-]':>8}  dominant dof"]
        for i, (f, z) in enumerate(zip(self.frequency, self.damping_ratio, strict=True)):
            dof = self.dof_names[int(np.argmax(self.energy_fraction[:, i]))]
            rows.append(f"{i + 1:>4}  {f:8.3f}  {z:8.3f}  {dof}")
        return "\n".join(rows)


@dataclass(frozen=True)
class LiftOff:
    """A wheel that loses contact with the road during a pass.

    Attributes
    ----------
    axle : int
        The axle, 1 for the front one.
    time : float
        When its contact force is least [s] (on the pass's time axis, which starts with
        the settling lead-in), or the middle of its longest flight (unilateral).
    position : float
        Where the axle is then, along the road [m].
    lateral : float or None
        The y of the wheel line [m] for a model whose wheels differ (a full car); None
        when both wheels of the axle carry the same force.
    force : float
        Its least contact force [N]: negative for the linear (bilateral) model, where a
        tyre would have to pull the road; 0 for the unilateral one.
    airborne : float
        Total time with a contact force <= 0: the wheel off the road [s].
    contact : str
        The contact model of the pass: 'bilateral' or 'unilateral'.
    """

    axle: int
    time: float
    position: float
    lateral: float | None
    force: float
    airborne: float
    contact: str

    def describe(self) -> str:
        """One sentence for messages."""
        wheel = "" if self.lateral is None else f", wheel line y = {self.lateral:g} m"
        where = f"at x = {self.position:.1f} m{wheel}, t = {self.time:.3f} s"
        if self.contact == "unilateral":
            return (
                f"axle {self.axle} lifts off the road for {1e3 * self.airborne:.0f} ms "
                f"({where}); contact modelled unilateral"
            )
        return (
            f"axle {self.axle} contact force goes negative ({self.force / 1e3:.3g} kN "
            f"{where}; {1e3 * self.airborne:.0f} ms below zero)"
        )


def lift_off(
    loads: MovingLoads, contact: str = "bilateral", wheels: bool = False
) -> LiftOff | None:
    """The worst loss of contact of a pass, or None.

    A contact force below ``-CONTACT_TOLERANCE`` × the static load is a loss of contact for
    the bilateral model (the worst: the least force relative to the static load); for the
    unilateral one, a force at most ``CONTACT_TOLERANCE`` × the static load (the wheel off
    the road; the worst: the longest flight). Round-off that only touches zero is neither.
    ``wheels`` says that the rows are single wheels with their own forces (a full car).
    """
    static = loads.static_force[:, None]
    force = loads.force
    if contact == "unilateral":
        off = force <= CONTACT_TOLERANCE * static
    else:
        off = force < -CONTACT_TOLERANCE * static
    if not np.any(off):
        return None
    if contact == "unilateral":
        j, k = _longest_flight(off)
    else:
        j, k = (int(i) for i in np.unravel_index(int(np.argmin(force / static)), force.shape))
    return LiftOff(
        axle=int(loads.axle[j]) + 1,
        time=float(loads.time[k]),
        position=float(loads.position[j, k]),
        lateral=float(loads.track_offset[j]) if wheels else None,
        force=float(force[j, k]),
        airborne=float(off[j].sum() * loads.dt),
        contact=contact,
    )


def _longest_flight(off: npt.NDArray[np.bool_]) -> tuple[int, int]:
    """(row, sample in the middle) of the longest run of True in ``off`` (rows × time)."""
    best = (0, 0, -1)  # row, middle, length
    for j, row in enumerate(off):
        edges = np.flatnonzero(np.diff(np.concatenate([[0], row.astype(np.int8), [0]])))
        for start, stop in zip(edges[0::2], edges[1::2], strict=True):
            if stop - start > best[2]:
                best = (j, (start + stop - 1) // 2, stop - start)
    return best[0], best[1]


#: Stretch of the pass integrated nonlinearly at a time before the solver checks whether
#: every wheel is back on the road and the linear solution can take over [s].
UNILATERAL_CHUNK = 0.25


def _lsim(system: Any, u: _Floats, time: _Floats, x0: _Floats) -> tuple[_Floats, _Floats]:
    """Outputs (n_out, n_time) and states (n_time, n_state) of ``system`` from ``x0``."""
    _, y, x = sps.lsim(system, u, time, X0=x0, interp=True)
    y = np.atleast_2d(y.T) if y.ndim > 1 else y[None, :]
    return y, x


def _groups(contact_profiles: Sequence[Profile]) -> list[tuple[Profile, list[bool]]]:
    """(profile, driven mask) for each distinct profile under the contact points."""
    distinct: list[Profile] = []
    for road in contact_profiles:
        if not any(road is seen for seen in distinct):
            distinct.append(road)
    return [(road, [c is road for c in contact_profiles]) for road in distinct]


class VehicleModel:
    """Linear multi-body vehicle on point-contact tyres.

    Subclasses define the body: its masses and how each axle's suspension attaches to it
    (:meth:`_body`). Everything else — matrices, static loads, transfer functions, axle-load
    histories — is shared, so a quarter car, a half car and a multi-axle truck are the same
    assembly.
    """

    name: str = "vehicle"
    #: The contact points, each with its suspension and tyre: whole axles for the
    #: pitch-plane models, single wheels (corners) for the full car.
    axles: tuple[Axle, ...]
    #: Lateral distance between the two wheel lines [m]; 0 loads the road along one line.
    track_width: float = 0.0
    #: The stated assumptions behind a preset's numbers (one sentence each), for reports.
    assumptions: tuple[str, ...] = ()
    #: Lateral position of each contact point from the centre line [m] (y left positive)
    #: for models that roll; None for pitch-plane models, whose axle forces
    #: :func:`roadvib.loads.on_wheel_lines` shares between two wheels.
    contact_lateral: tuple[float, ...] | None = None

    # -- body definition (subclasses) -----------------------------------------------------
    def _body(self) -> tuple[_F64, _F64, _F64, tuple[str, ...]]:
        """Body inertia (n_body,), attachment matrix E (n_contacts, n_body), gravity load
        (n_body,) [N] and DOF names. Body point above axle j moves by ``E[j] @ q_body``."""
        raise NotImplementedError

    # -- assembly -------------------------------------------------------------------------
    @property
    def n_contacts(self) -> int:
        """Number of contact points (:attr:`axles`): one per axle for the pitch-plane
        models, one per wheel for the full car."""
        return len(self.axles)

    @property
    def n_axles(self) -> int:
        """Number of physical axles (a two-axle full car: 2, with 4 contact points)."""
        return int(np.unique(self.contact_axle).size)

    @property
    def axle_positions(self) -> npt.NDArray[np.float64]:
        """Distance of each axle behind the front axle [m]."""
        return np.array([a.position for a in self.axles])

    @property
    def contact_axle(self) -> npt.NDArray[np.intp]:
        """The axle (0 for the front one) of each contact point."""
        return np.arange(self.n_contacts)

    @property
    def contact_names(self) -> tuple[str, ...]:
        """Names of the contact points, axles counted from 1 at the front: 'axle 1', ...
        ('axle 1 left', 'axle 1 right', ... for a full car)."""
        return tuple(f"axle {j + 1}" for j in range(self.n_contacts))

    @property
    def dof_names(self) -> tuple[str, ...]:
        """Names of the degrees of freedom, in matrix order."""
        return self._body()[3] + tuple(f"{name} hop" for name in self.contact_names)

    def _extra_stiffness(self, n_dof: int) -> npt.NDArray[np.float64] | None:
        """Springs beyond suspensions and tyres (a full car's anti-roll bars) [N/m, N m/rad];
        None for none."""
        return None

    def _matrices(self, tyre_damping: bool = True) -> _Matrices:
        """Mass, damping, stiffness (tyres real) and tyre vectors."""
        inertia, attach, _, _ = self._body()
        n_body, n_ax = inertia.size, self.n_contacts
        # suspension j stretches by d_j = G[j] @ q, G = [E, -I]
        G = np.hstack([attach, -np.eye(n_ax)])
        ks = np.array([a.suspension_stiffness for a in self.axles])
        cs = np.array([a.suspension_damping for a in self.axles])
        kt = np.array([a.tyre_stiffness for a in self.axles])
        ct = np.array([a.equivalent_tyre_damping for a in self.axles])
        M = np.diag(np.concatenate([inertia, [a.mass for a in self.axles]]))
        K = G.T @ (ks[:, None] * G)
        extra = self._extra_stiffness(n_body + n_ax)
        if extra is not None:
            K = K + extra
        C = G.T @ (cs[:, None] * G)
        axle_dofs = n_body + np.arange(n_ax)
        K[axle_dofs, axle_dofs] += kt
        if tyre_damping:
            C[axle_dofs, axle_dofs] += ct
        return M, C, K, kt, ct, axle_dofs

    @property
    def mass_matrix(self) -> npt.NDArray[np.float64]:
        """Mass matrix M [kg, kg m²]."""
        return self._matrices()[0]

    @property
    def stiffness_matrix(self) -> npt.NDArray[np.float64]:
        """Stiffness matrix K with real tyre springs [N/m, N m/rad]."""
        return self._matrices()[2]

    @property
    def damping_matrix(self) -> npt.NDArray[np.float64]:
        """Viscous damping matrix C of the suspensions [N s/m] (tyre hysteresis excluded)."""
        return self._matrices(tyre_damping=False)[1]

    @property
    def total_mass(self) -> float:
        """Mass of body and axles [kg]."""
        _, _, gravity, _ = self._body()
        return float(gravity.sum() / GRAVITY + sum(a.mass for a in self.axles))

    @property
    def static_axle_loads(self) -> npt.NDArray[np.float64]:
        """Static load of each axle, its wheels together [N] (:attr:`static_loads` is per
        contact point: per wheel for a full car)."""
        # float64 already (weights): numpy's stubs say integers
        return np.bincount(self.contact_axle, weights=self.static_loads).astype(np.float64)

    @property
    def axle_stations(self) -> npt.NDArray[np.float64]:
        """Distance of each axle behind the front axle [m], once per axle."""
        _, first = np.unique(self.contact_axle, return_index=True)
        return self.axle_positions[first]

    @property
    def static_loads(self) -> npt.NDArray[np.float64]:
        """Static contact force of each contact point [N] (each axle; each wheel of a full
        car), from the equilibrium K q = weight.

        Statically indeterminate vehicles (three or more axles on one rigid body) share the
        weight according to their spring stiffnesses, as the real vehicle does.
        """
        _, _, K, kt, _, axle_dofs = self._matrices()
        _, _, gravity, _ = self._body()
        weight = np.concatenate([-gravity, -GRAVITY * np.array([a.mass for a in self.axles])])
        q = np.linalg.solve(K, weight)
        return -kt * q[axle_dofs]

    def modes(self) -> Modes:
        """Natural frequencies [Hz], damping ratios [-] and shapes of the under-damped modes.

        From the eigenvalues of the first-order system with suspension dashpots and the
        tyres' equivalent viscous damping (see module docstring).
        """
        lam, vec = self._eigen()
        keep = lam.imag > 1e-9
        lam, vec = lam[keep], vec[:, keep]
        order = np.argsort(np.abs(lam))
        lam, vec = lam[order], vec[:, order]
        mass = np.diag(self.mass_matrix)
        shapes = vec[: mass.size]
        shapes = shapes / shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
        energy = np.abs(shapes) ** 2 * mass[:, None]
        return Modes(
            frequency=np.abs(lam) / (2 * np.pi),
            damping_ratio=-lam.real / np.abs(lam),
            shapes=shapes,
            dof_names=self.dof_names,
            energy_fraction=energy / energy.sum(axis=0),
        )

    def _state_space(self) -> tuple[_Floats, _Floats]:
        """A, B (inputs: road elevation then road vertical velocity under each axle)."""
        M, C, K, kt, ct, axle_dofs = self._matrices()
        n = M.shape[0]
        Minv = np.linalg.inv(M)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
        Bf = np.zeros((n, 2 * self.n_contacts))
        Bf[axle_dofs, np.arange(self.n_contacts)] = kt
        Bf[axle_dofs, self.n_contacts + np.arange(self.n_contacts)] = ct
        B = np.vstack([np.zeros((n, 2 * self.n_contacts)), Minv @ Bf])
        return A, B

    def _eigen(self) -> tuple[npt.NDArray[Any], npt.NDArray[Any]]:
        A, _ = self._state_space()
        return np.linalg.eig(A)

    def settling_time(self, tolerance: float = SETTLING_TOLERANCE) -> float:
        """Time for the slowest free vibration to decay by ``tolerance`` [s].

        ``ln(1/tolerance) / min(-Re λ)`` over the system's eigenvalues λ. This is the flat
        lead-in and lead-out that a computed pass carries on each side (see
        :meth:`axle_loads`).
        """
        lam, _ = self._eigen()
        decay = float(np.min(-lam.real))
        # an undamped mode has Re λ = 0 only up to round-off (|Re λ| ~ 1e-16 |λ|, of either
        # sign with different LAPACK builds): compare with the scale of the eigenvalues
        if decay <= UNDAMPED_DECAY * float(np.max(np.abs(lam))):
            raise ValueError(
                "the vehicle has an undamped mode (no suspension damping and no tyre loss "
                "factor): its free vibration never settles; give suspension_damping > 0 N s/m"
            )
        return math.log(1.0 / tolerance) / decay

    # -- frequency domain -------------------------------------------------------------------
    def load_transfer(
        self, frequency: npt.ArrayLike, speed: float, driven: Sequence[bool] | None = None
    ) -> npt.NDArray[np.complex128]:
        """Dynamic contact force per unit harmonic profile elevation [N/m].

        Parameters
        ----------
        frequency : array_like, shape (n_frequency,)
            Frequencies [Hz] (negative allowed: the result is Hermitian in frequency).
        speed : float
            Vehicle speed [m/s].
        driven : array_like of bool, shape (n_contacts,), optional
            The contact points that follow the profile (default all); the others roll on
            a flat road (a full car with the profile under one side).

        Returns
        -------
        ndarray, complex, shape (n_contacts, n_frequency)
            Contact force of each contact point for a profile z(x) = e^{i 2π x f / v}, phase
            referred to the profile under the FRONT axle: axle j, a distance L_j behind, meets
            the same elevation L_j / v later, so the wheelbase delay e^{-iω L_j / v} (the paper's
            "wheel base filtering") is included. Tyre damping is hysteretic,
            k (1 + i n sgn ω). Convention e^{+iωt}.
        """
        speed = _checks.positive("speed", speed, "m/s")
        f = np.atleast_1d(np.asarray(_checks.finite("frequency", frequency, "Hz"), dtype=float))
        omega = 2 * np.pi * f
        M, C, K, kt, _, axle_dofs = self._matrices(tyre_damping=False)
        n_loss = np.array([a.tyre_loss_factor for a in self.axles])
        # complex tyre stiffness (n_f, n_contacts)
        kt_c = kt[None, :] * (1.0 + 1j * n_loss[None, :] * np.sign(omega)[:, None])
        D = K[None] - omega[:, None, None] ** 2 * M[None] + 1j * omega[:, None, None] * C[None]
        D = D.astype(complex)
        D[:, axle_dofs, axle_dofs] += kt_c - kt[None, :]
        delay = np.exp(-1j * omega[:, None] * self.axle_positions[None, :] / speed)
        if driven is not None:
            delay = delay * np.asarray(driven, dtype=bool)[None, :]
        rhs = np.zeros((f.size, M.shape[0]), dtype=complex)
        rhs[:, axle_dofs] = kt_c * delay
        q = np.linalg.solve(D, rhs[..., None])[..., 0]
        force: npt.NDArray[np.complex128] = kt_c * (delay - q[:, axle_dofs])
        return force.T

    # -- axle-load histories ----------------------------------------------------------------
    def axle_loads(
        self,
        profile: Profile,
        speed: float,
        method: str = "frequency",
        *,
        sampling_rate: float | None = None,
        contact: str = "bilateral",
        settling_tolerance: float = SETTLING_TOLERANCE,
        lane_offset: float = 0.0,
        right_profile: Profile | None = None,
    ) -> MovingLoads:
        """Wheel positions and total contact forces for one pass over ``profile``.

        Parameters
        ----------
        profile : Profile
            Road elevation [m]. Beyond its ends the road continues flat at the end values.
        speed : float
            Constant vehicle speed [m/s].
        method : {'frequency', 'time'}
            'frequency' (the paper's): the elevation under the front axle is Fourier
            transformed, multiplied by :meth:`load_transfer` and transformed back.
            'time': state-space integration (scipy), tyre hysteresis replaced by the
            equivalent viscous damping; needed for tyre lift-off.
        sampling_rate : float, optional
            Sampling rate of the result [Hz]; default ``speed / profile.dx`` (one sample per
            profile point).
        contact : {'bilateral', 'unilateral'}
            'unilateral' (time method only) lets a wheel lift off: the contact force never
            goes below zero.
        settling_tolerance : float
            Relative amplitude to which free vibration must have decayed at the edges [-].
        lane_offset : float
            Lateral position y of the vehicle's centre line [m].
        right_profile : Profile, optional
            The road under the right-hand wheels (y below the centre line) of a model that
            rolls (:attr:`contact_lateral`); default ``profile`` under every wheel. It must
            share ``profile``'s start and end [m].

        Returns
        -------
        MovingLoads
            With ``track_width > 0`` two rows per axle, each wheel with half the axle
            force on its wheel line ``lane_offset ± track_width / 2`` (``loads.axle`` names
            the axle; :meth:`MovingLoads.per_axle` adds them back up); else one row per
            axle on ``lane_offset``. ``metadata['lift_off']`` is a :class:`LiftOff` when a
            wheel loses contact, else None (the bilateral model also warns).

            Time t = 0 when the front axle is a settling distance ``d = speed *
            settling_time`` before the profile's start; the record ends when the last axle is
            ``d`` past the profile's end, so forces are static (to ``settling_tolerance``) at
            both ends.

        Notes
        -----
        Padding rule of the frequency method (no wrap-around, no start-up transient): the
        periodic signal under the front axle is ``[flat z0: 2d + L] [profile] [flat z1: L + d]
        [cosine z1 -> z0: d] [flat z0 up to a fast FFT length]``, with L the wheelbase
        (front-to-last-axle distance) and d the settling distance. Every axle then meets at
        least ``d`` of flat road between the (smooth) wrap-around junction and the returned
        window, and the window closes before the junction reaches any axle.
        """
        contact_profiles = self._contact_profiles(profile, right_profile)
        speed = _checks.positive("speed", speed, "m/s")
        if method not in ("frequency", "time"):
            raise ValueError(f"method must be 'frequency' or 'time', got {method!r}")
        if contact not in ("bilateral", "unilateral"):
            raise ValueError(f"contact must be 'bilateral' or 'unilateral', got {contact!r}")
        if contact == "unilateral" and method != "time":
            raise ValueError("contact='unilateral' needs method='time' (it is nonlinear)")
        if sampling_rate is None:
            sampling_rate = speed / profile.dx
        sampling_rate = _checks.positive("sampling_rate", sampling_rate, "Hz")
        tol = _checks.in_range(
            "settling_tolerance", settling_tolerance, 0.0, 0.1, "-", low_inclusive=False
        )
        dt = 1.0 / sampling_rate
        settle = speed * self.settling_time(tol)  # settling distance d [m]
        wheelbase = float(self.axle_positions.max())
        # returned window, in front-axle position
        front_start = profile.start - settle
        front_end = profile.end + wheelbase + settle
        n_out = math.floor((front_end - front_start) / (speed * dt) + 1e-9) + 1
        time = dt * np.arange(n_out)
        front = front_start + speed * time
        position = front[None, :] - self.axle_positions[:, None]
        static = self.static_loads
        if method == "frequency":
            dynamic = sum(
                self._dynamic_loads_frequency(road, driven, speed, dt, settle, wheelbase, n_out)
                for road, driven in _groups(contact_profiles)
            )
        else:
            dynamic = self._dynamic_loads_time(
                contact_profiles, speed, time, position, contact, static
            )
        force = static[:, None] + dynamic
        lane_offset = float(_checks.finite("lane_offset", lane_offset, "m"))
        lateral = 0.0 if self.contact_lateral is None else np.asarray(self.contact_lateral)
        axle_force = MovingLoads(
            time=time,
            position=position,
            force=force,
            static_force=static,
            speed=speed,
            track_offset=lane_offset + lateral,
            metadata={"vehicle": self.name, "method": method, "contact": contact},
            axle=self.contact_axle,
        )
        loss = lift_off(axle_force, contact, wheels=self.contact_lateral is not None)
        axle_force.metadata["lift_off"] = loss
        if loss is not None and contact == "bilateral":
            _checks.warn_user(
                f"{self.name} at {speed:.3g} m/s ({3.6 * speed:.3g} km/h): "
                f"{loss.describe()}; the linear model is invalid there (the tyre would "
                "pull the road); rerun with contact='unilateral' (time method)",
                _checks.AccuracyWarning,
            )
        if self.contact_lateral is not None:  # the model's own wheels
            return axle_force
        return on_wheel_lines(axle_force, self.track_width)

    def _contact_profiles(self, profile: Profile, right_profile: Profile | None) -> list[Profile]:
        """The road profile under each contact point (checked)."""
        for name, road in (("profile", profile), ("right_profile", right_profile)):
            if road is not None and not isinstance(road, Profile):
                raise TypeError(f"{name} must be a Profile, got {type(road).__name__}")
        if right_profile is None:
            return [profile] * self.n_contacts
        if self.contact_lateral is None:
            raise ValueError(
                f"{self.name} is a pitch-plane model: both wheels of an axle follow one "
                "profile; give right_profile only to a model that rolls (FullCar)"
            )
        if (
            abs(right_profile.start - profile.start) > 1e-9
            or abs(right_profile.end - profile.end) > 1e-9
        ):
            raise ValueError(
                f"right_profile must span profile's [{profile.start:g}, {profile.end:g}] m, "
                f"got [{right_profile.start:g}, {right_profile.end:g}] m"
            )
        return [right_profile if y < 0 else profile for y in self.contact_lateral]

    def _dynamic_loads_frequency(
        self,
        profile: Profile,
        driven: Sequence[bool],
        speed: float,
        dt: float,
        settle: float,
        wheelbase: float,
        n_out: int,
    ) -> _Floats:
        step = speed * dt  # front-axle travel per sample [m]
        z0, z1 = float(profile.z[0]), float(profile.z[-1])
        # samples before the returned window, which starts with the front axle at
        # profile.start - settle: the lead covers a settling distance and the wheelbase
        # on the flat before it, and the grid holds the window's positions exactly
        n_lead = math.ceil((settle + wheelbase) / step - 1e-9)
        front_start = profile.start - settle
        core_end = profile.end + wheelbase + settle  # end of the returned window
        n_core = n_lead + n_out
        n_ramp = math.ceil(settle / step)
        n_total = fft.next_fast_len(n_core + n_ramp + 1, real=True)
        X = front_start + step * (np.arange(n_total) - n_lead)
        z = profile.elevation(X)
        # smooth return to z0 after the window, then flat z0 up to the FFT length
        s = np.clip((X - core_end) / (n_ramp * step), 0.0, 1.0)
        z = np.where(X > core_end, z1 + (z0 - z1) * np.sin(0.5 * np.pi * s) ** 2, z)
        spectrum = fft.rfft(z - z0)  # constant offsets carry no force (H(0) = 0)
        frequency = fft.rfftfreq(n_total, dt)
        transfer = transfer_cache.load_transfer(self, frequency, speed, driven)
        if n_total % 2 == 0:
            # the Nyquist bin of a real signal must be real: keep the real part of H there
            transfer[:, -1] = transfer[:, -1].real
        forces: _Floats = fft.irfft(transfer * spectrum[None, :], n=n_total, axis=-1)
        return forces[:, n_lead : n_lead + n_out]

    def _dynamic_loads_time(
        self,
        profiles: Sequence[Profile],
        speed: float,
        time: npt.NDArray[np.floating[Any]],
        position: npt.NDArray[np.floating[Any]],
        contact: str,
        static: _Floats,
    ) -> _Floats:
        A, B = self._state_space()
        M, _, K, kt, ct, axle_dofs = self._matrices()
        n_ax = self.n_contacts
        # road elevation and its rate under each contact point (n_contacts, n_time)
        z_road = np.stack([road.elevation(x) for road, x in zip(profiles, position, strict=True)])
        slope = np.stack(
            [np.interp(x, road.x, road.slope()) for road, x in zip(profiles, position, strict=True)]
        )
        zdot_road = speed * slope
        u = np.vstack([z_road, zdot_road]).T
        n = M.shape[0]
        # start in static equilibrium on the flat lead-in, lifted by the road under each
        # tyre (a rigid lift when every tyre starts at the same elevation)
        x0 = np.zeros(2 * n)
        lift = np.zeros(n)
        lift[axle_dofs] = kt * z_road[:, 0]
        x0[:n] = np.linalg.solve(K, lift)
        Cout = np.zeros((n_ax, 2 * n))
        Cout[np.arange(n_ax), axle_dofs] = -kt
        Cout[np.arange(n_ax), n + axle_dofs] = -ct
        Dout = np.hstack([np.diag(kt), np.diag(ct)])
        system = sps.StateSpace(A, B, Cout, Dout)
        dynamic, states = _lsim(system, u, time, x0)
        if contact == "bilateral" or np.all(
            static[:, None] + dynamic >= -CONTACT_TOLERANCE * static[:, None]
        ):
            return dynamic
        logger.info("wheel lift-off: integrating the unilateral-contact model")
        return self._dynamic_loads_unilateral(system, u, time, dynamic, states, static, axle_dofs)

    def _dynamic_loads_unilateral(
        self,
        system: Any,
        u: _Floats,
        time: _Floats,
        dynamic: _Floats,
        states: _Floats,
        static: _Floats,
        axle_dofs: npt.NDArray[np.intp],
    ) -> _Floats:
        """The unilateral pass: the linear solution while every tyre presses, the nonlinear
        ODE (solve_ivp) from just before a tyre would pull until every wheel is back on the
        road, then the linear solution again from that state -- the same equations
        wherever the contact forces are positive, at a fraction of the cost of integrating
        the whole record nonlinearly (tested against that)."""
        A, B, Cout, Dout = system.A, system.B, system.C, system.D
        M = self.mass_matrix
        n = M.shape[0]
        inv_mass = 1.0 / np.diag(M)[axle_dofs]
        dt = time[1] - time[0]
        floor = CONTACT_TOLERANCE * static[:, None]

        def inputs(t: float) -> _Floats:
            k = min(max((t - time[0]) / dt, 0.0), time.size - 1.000001)
            i = int(k)
            w = k - i
            value: _Floats = (1 - w) * u[i] + w * u[i + 1]
            return value

        def rhs(t: float, x: _Floats) -> _Floats:
            ui = inputs(t)
            linear = Cout @ x + Dout @ ui
            lost = np.minimum(static + linear, 0.0)  # the tyre cannot pull the wheel down
            dx: _Floats = A @ x + B @ ui
            dx[n + axle_dofs] -= lost * inv_mass
            return dx

        out = dynamic.copy()
        chunk = max(10, round(UNILATERAL_CHUNK / dt))
        last = time.size - 1
        k = max(int(np.flatnonzero(np.any(static[:, None] + dynamic < -floor, axis=0))[0]) - 1, 0)
        state = states[k]
        while True:
            stop = last if last - (k + chunk) < 3 else k + chunk
            window = slice(k, stop + 1)
            sol = integrate.solve_ivp(
                rhs,
                (time[k], time[stop]),
                state,
                t_eval=time[window],
                max_step=2 * dt,
                rtol=1e-8,
                atol=1e-10,
            )
            if not sol.success:  # pragma: no cover - solver failure is reported, not hidden
                raise RuntimeError(f"unilateral-contact integration failed: {sol.message}")
            linear = Cout @ sol.y + Dout @ u[window].T
            out[:, window] = np.maximum(static[:, None] + linear, 0.0) - static[:, None]
            state = sol.y[:, -1]
            if stop == last:
                return out
            if np.any(static + linear[:, -1] <= floor[:, 0]):
                k = stop  # a wheel still in the air: go on with the nonlinear model
                continue
            # every wheel on the road: linear again from here, until a tyre would pull
            rest, rest_states = _lsim(system, u[stop:], time[stop:] - time[stop], state)
            out[:, stop:] = rest
            lost = np.flatnonzero(np.any(static[:, None] + rest < -floor, axis=0))
            if lost.size == 0:
                return out
            k = stop + max(int(lost[0]) - 1, 0)
            state = rest_states[k - stop]
