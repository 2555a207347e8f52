"""Crossings on which a wheel leaves the road: the vehicle stepped with tyres that can lose
contact (:class:`Unilateral`), for :func:`roadvib.design.calming.calming_curve`.

While a set of tyres is off the road the vehicle is linear without them, so each step is
the exact first-order hold of that set's equations (:func:`discrete_hold`); the steps run in
a compiled loop (:func:`unilateral_steps`, numba, cached on disk: ~0.3 ms a step in Python
over the small matrices), the Python loop kept as its reference (:data:`COMPILED_STEPS`).
Units: SI (m, s, N, kg).
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np
from scipy import linalg

from roadvib.vehicles import VehicleModel
from roadvib.vehicles.transfer_cache import content_key

__all__ = [
    "COMPILED_STEPS",
    "Unilateral",
    "discrete_hold",
    "unilateral_kernel",
    "unilateral_model",
    "unilateral_steps",
]


def discrete_hold(
    A: np.ndarray, B: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First-order-hold discretisation of x' = A x + B u (u linear over each step, as
    ``scipy.signal.lsim(interp=True)``): x[k+1] = Φ x[k] + Γ0 u[k] + Γ1 u[k+1]."""
    n, m = A.shape[0], B.shape[1]
    block = np.zeros((n + 2 * m, n + 2 * m))
    block[:n, :n], block[:n, n : n + m] = A * dt, B * dt
    block[n : n + m, n + m :] = np.eye(m)
    E = linalg.expm(block)
    phi, g1, g2 = E[:n, :n], E[:n, n : n + m], E[:n, n + m :]
    return phi, g1 - g2, g2


class Unilateral:
    """The vehicle on a road it can leave: the equations of :mod:`roadvib.vehicles.model`
    (tyres the equivalent viscous dashpot of its time method), each tyre's force
    max(0, static + k_t (r - z) + c_t (r' - z')) [N]. Piecewise linear: while a set of tyres
    is off the road the system is linear without them, loaded by their lost static force;
    each step [t_k, t_k+1] takes the set whose total force is <= 0 at t_k (first-order hold
    of the road, exact within a set; the switch is resolved to one step)."""

    def __init__(self, vehicle: VehicleModel, dt: float) -> None:
        M, K, C = vehicle.mass_matrix, vehicle.stiffness_matrix, vehicle.damping_matrix
        n, nc = M.shape[0], vehicle.n_contacts
        self.hop = n - nc + np.arange(nc)
        self.kt = np.array([a.tyre_stiffness for a in vehicle.axles])
        self.ct = np.array([a.equivalent_tyre_damping for a in vehicle.axles])
        self.static = vehicle.static_loads
        self.inv_mass = np.linalg.inv(M)
        self.suspension_k = K.copy()
        self.suspension_k[self.hop, self.hop] -= self.kt  # springs without the tyres
        self.suspension_c = C
        self.n, self.nc, self.dt = n, nc, dt
        self._modes: dict[tuple[bool, ...], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._stacked: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def mode(self, on: tuple[bool, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Φ, Γ0, Γ1) with the tyres ``on`` (bools) on the road; inputs [r, r', 1]."""
        if on not in self._modes:
            n, nc = self.n, self.nc
            k, c = self.suspension_k.copy(), self.suspension_c.copy()
            B = np.zeros((n, 2 * nc + 1))
            for j, touching in enumerate(on):
                if touching:
                    k[self.hop[j], self.hop[j]] += self.kt[j]
                    c[self.hop[j], self.hop[j]] += self.ct[j]
                    B[self.hop[j], j], B[self.hop[j], nc + j] = self.kt[j], self.ct[j]
                else:  # its dynamic force is minus its static load
                    B[self.hop[j], -1] = -self.static[j]
            A = np.block([[np.zeros((n, n)), np.eye(n)], [-self.inv_mass @ k, -self.inv_mass @ c]])
            Bs = np.vstack([np.zeros((n, 2 * nc + 1)), self.inv_mass @ B])
            self._modes[on] = discrete_hold(A, Bs, self.dt)
        return self._modes[on]

    def _step(self, x: np.ndarray, u: np.ndarray, k: int, on: np.ndarray) -> np.ndarray:
        """State at step k + 1 from step k with the tyres ``on`` (n_s, n_c) on the road."""
        if on.all():
            phi, g0, g1 = self.mode((True,) * self.nc)
            state: np.ndarray = x @ phi.T + u[:, :, k] @ g0.T + u[:, :, k + 1] @ g1.T
            return state
        out = np.empty_like(x)
        codes = on @ (1 << np.arange(self.nc))
        for code in np.unique(codes):
            phi, g0, g1 = self.mode(tuple(bool(code >> j & 1) for j in range(self.nc)))
            hit = codes == code
            out[hit] = x[hit] @ phi.T + u[hit, :, k] @ g0.T + u[hit, :, k + 1] @ g1.T
        return out

    def _free(self, x: np.ndarray, n_t: int, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Seat acceleration (n_s, n_t) [m/s²] and least tyre force (n_s,) [N] of the free
        vibration from states ``x`` on a flat road at 0, every tyre on it (modal, exact)."""
        n, hop = self.n, self.hop
        k, c = self.suspension_k.copy(), self.suspension_c.copy()
        k[hop, hop] += self.kt
        c[hop, hop] += self.ct
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-self.inv_mass @ k, -self.inv_mass @ c]])
        lam, vec = np.linalg.eig(A)
        # the outputs as rows on the state: seat acceleration, then each tyre's dynamic force
        outputs = np.zeros((1 + self.nc, 2 * n))
        outputs[0] = (row @ self.inv_mass) @ np.hstack([-k, -c])
        outputs[1 + np.arange(self.nc), hop] = -self.kt
        outputs[1 + np.arange(self.nc), n + hop] = -self.ct
        modal = np.linalg.solve(vec, x.T)  # (2n, n_s)
        weights = (outputs @ vec)[:, :, None] * modal[None]  # (n_out, 2n, n_s)
        decay = np.exp(lam[:, None] * (self.dt * np.arange(n_t)))  # (2n, n_t)
        out = np.einsum("oms,mt->ost", weights, decay, optimize=True).real
        force = self.static[:, None, None] + out[1:]
        return out[0], force.min(axis=(0, 2))

    def modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Φ, Γ0, Γ1) of every set of tyres on the road, stacked by the set's code
        (bit j: tyre j on), shapes (2^n_c, 2n, 2n) and (2^n_c, 2n, 2 n_c + 1)
        (:meth:`mode`)."""
        if self._stacked is None:
            sets = [
                tuple(bool(code >> j & 1) for j in range(self.nc)) for code in range(2**self.nc)
            ]
            phi, g0, g1 = zip(*(self.mode(on) for on in sets), strict=True)
            self._stacked = (np.stack(phi), np.stack(g0), np.stack(g1))
        return self._stacked

    def _stepped(
        self,
        x: np.ndarray,
        u: np.ndarray,
        k: int,
        last: int,
        accel: np.ndarray,
        airborne: np.ndarray,
        row: np.ndarray,
    ) -> tuple[np.ndarray, int]:
        """Step from ``x`` at step ``k`` (filling ``accel`` and ``airborne`` in place) until
        the end or, past ``last``, every tyre back on the road; returns (x, k) there. The
        compiled loop (:func:`unilateral_steps`) where numba is installed, else
        :meth:`_step` in Python: the same operations (round-off apart)."""
        n_t = u.shape[2]
        steps = unilateral_kernel()
        if steps is not None:
            phi, g0, g1 = self.modes()
            k = steps(
                x, u, k, last, accel, airborne, row, self.static, self.kt, self.ct, self.hop,
                self.suspension_k, self.suspension_c, self.inv_mass, phi, g0, g1, self.dt,
            )  # fmt: skip
            return x, k
        n, hop = self.n, self.hop
        nc = self.nc
        while True:
            q, qd = x[:, :n], x[:, n:]
            force = self.static + self.kt * (u[:, :nc, k] - q[:, hop])
            force = force + self.ct * (u[:, nc : 2 * nc, k] - qd[:, hop])
            on = force > 0.0
            load = -(q @ self.suspension_k.T) - qd @ self.suspension_c.T
            load[:, hop] += np.where(on, force, 0.0) - self.static
            accel[:, k] = (load @ self.inv_mass.T) @ row
            airborne += self.dt * ~on.all(axis=1)
            if k == n_t - 1 or (k > last and on.all()):
                return x, k
            x = self._step(x, u, k, on)
            k += 1

    def run(
        self, road: np.ndarray, rate: np.ndarray, row: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Seat acceleration (n_s, n_t) [m/s²] and time off the road of any tyre (n_s,) [s]
        for roads ``road`` and their rates ``rate`` under each tyre (n_s, n_c, n_t) [m,
        m/s], from static equilibrium (every road 0 on a flat start).

        At rest until the road first moves; stepped while it moves and until every tyre
        is back on it; then the free vibration of the linear system (exact), unless a tyre
        would leave the road again (then stepped to the end)."""
        n_s, _, n_t = road.shape
        u = np.concatenate([road, rate, np.ones((n_s, 1, n_t))], axis=1)  # (n_s, 2nc+1, n_t)
        # round-off (sin²(π) ~ 1e-33) is not a moving road
        tiny = 1e-12 * max(float(np.max(np.abs(road))), float(np.max(np.abs(rate))) * self.dt)
        moving = np.flatnonzero(
            np.any((np.abs(road) > tiny) | (np.abs(rate) * self.dt > tiny), (0, 1))
        )
        accel, airborne = np.zeros((n_s, n_t)), np.zeros(n_s)
        if moving.size == 0:
            return accel, airborne
        k, last = max(int(moving[0]) - 1, 0), int(moving[-1])
        if last == n_t - 1:  # a road that does not return to 0: no free vibration about 0
            last = n_t
        x = np.zeros((n_s, 2 * self.n))
        while True:
            # stepped to the end, or past the road's last move with every tyre on it
            x, k = self._stepped(x, u, k, last, accel, airborne, row)
            if k == n_t - 1:
                return accel, airborne
            free, least = self._free(x, n_t - k, row)
            if np.all(least > 0):
                accel[:, k:] = free
                return accel, airborne
            last = n_t  # it leaves the road again: step to the end
            x = self._step(x, u, k, np.ones((n_s, self.nc), dtype=bool))
            k += 1


#: The :class:`Unilateral` models made by :func:`unilateral_model`, by content (a design's
#: candidates cross with a few cars at one time step: each set's matrix exponentials,
#: 2^n_c of them, are then computed once instead of at every crossing).
_MODELS: OrderedDict[str, Unilateral] = OrderedDict()
#: How many models are kept (each a few kB).
MODELS_KEPT = 16


def unilateral_model(vehicle: VehicleModel, dt: float) -> Unilateral:
    """The :class:`Unilateral` model of ``vehicle`` at the time step ``dt`` [s], made once
    per content (the vehicle's matrices, tyres and static loads, and ``dt``) and then kept
    (:data:`_MODELS`): the same numbers as a new one, its modes already computed."""
    tyres = [
        (a.tyre_stiffness, a.tyre_loss_factor, a.equivalent_tyre_damping) for a in vehicle.axles
    ]
    key = content_key(
        repr(float(dt)),
        (
            vehicle.mass_matrix,
            vehicle.damping_matrix,
            vehicle.stiffness_matrix,
            tyres,
            vehicle.static_loads,
        ),
    )
    if key in _MODELS:
        _MODELS.move_to_end(key)
        return _MODELS[key]
    model = _MODELS[key] = Unilateral(vehicle, dt)
    while len(_MODELS) > MODELS_KEPT:
        _MODELS.popitem(last=False)
    return model


#: Whether :class:`Unilateral` steps through the compiled loop (numba); False: the
#: Python loop (tests compare the two).
COMPILED_STEPS = True


def unilateral_kernel() -> Any:
    """The compiled stepping loop of :class:`Unilateral` (numba, cached on disk), or None
    without numba or with :data:`COMPILED_STEPS` off."""
    if not COMPILED_STEPS:
        return None
    global _KERNEL
    if _KERNEL is None:
        try:
            import numba
        except ImportError:  # pragma: no cover - numba is a dependency
            return None
        _KERNEL = numba.njit(cache=True)(unilateral_steps)
    return _KERNEL


_KERNEL: Any = None


def unilateral_steps(
    x: np.ndarray, u: np.ndarray, k: int, last: int, accel: np.ndarray,
    airborne: np.ndarray, row: np.ndarray, static: np.ndarray, kt: np.ndarray,
    ct: np.ndarray, hop: np.ndarray, sus_k: np.ndarray, sus_c: np.ndarray,
    inv_mass: np.ndarray, phi: np.ndarray, g0: np.ndarray, g1: np.ndarray, dt: float,
) -> int:  # fmt: skip
    """:meth:`Unilateral._stepped`'s loop, compiled: the state ``x`` (n_s, 2n) advanced
    in place from step ``k``; returns the step it stops at (the end, or past ``last`` with
    every tyre on the road). ``phi``, ``g0``, ``g1``: every set's (Φ, Γ0, Γ1) by its code
    (:meth:`Unilateral.modes`)."""
    n_s, n_u, n_t = u.shape
    n2 = x.shape[1]
    n = n2 // 2
    nc = hop.shape[0]
    on = np.zeros((n_s, nc), dtype=np.bool_)
    force = np.zeros((n_s, nc))
    load = np.zeros(n)
    new = np.zeros(n2)
    while True:
        every = True
        for i in range(n_s):
            off = False
            for j in range(nc):
                h = hop[j]
                f = static[j] + kt[j] * (u[i, j, k] - x[i, h])
                f = f + ct[j] * (u[i, nc + j, k] - x[i, n + h])
                force[i, j] = f
                on[i, j] = f > 0.0
                off = off or not on[i, j]
            every = every and not off
            for a in range(n):
                total = 0.0
                for b in range(n):
                    total -= x[i, b] * sus_k[a, b]
                total2 = 0.0
                for b in range(n):
                    total2 += x[i, n + b] * sus_c[a, b]
                load[a] = total - total2
            for j in range(nc):
                load[hop[j]] += (force[i, j] if on[i, j] else 0.0) - static[j]
            acc = 0.0
            for a in range(n):
                m_a = 0.0
                for b in range(n):
                    m_a += load[b] * inv_mass[a, b]
                acc += m_a * row[a]
            accel[i, k] = acc
            if off:
                airborne[i] += dt
        if k == n_t - 1 or (k > last and every):
            return k
        for i in range(n_s):
            code = 0
            for j in range(nc):
                if on[i, j]:
                    code += 1 << j
            for a in range(n2):
                total = 0.0
                for b in range(n2):
                    total += x[i, b] * phi[code, a, b]
                for c in range(n_u):
                    total += u[i, c, k] * g0[code, a, c] + u[i, c, k + 1] * g1[code, a, c]
                new[a] = total
            for a in range(n2):
                x[i, a] = new[a]
        k += 1
