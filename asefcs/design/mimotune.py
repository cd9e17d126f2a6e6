r"""Multi-model tuning of the modal channels (:mod:`asefcs.design.structured`) by gradient-based nonsmooth optimisation.

The problem, at every design point p (a ROM at a flight condition) at once:

.. math::  \min_\theta\; \sum_p \int \lVert S\,T K N\rVert_F^2\,d\omega \quad\text{subject to}\quad g_i(\theta) \le 0

with the requirements of :mod:`asefcs.design.mimocheck` as the constraints g_i, each with a small internal margin
so that the exact check passes: per closed-loop eigenvalue (target damping, no loss of damping, a floor on the
damping of the other closed-loop poles, stability) and per frequency of the grid (the loop-at-a-time margins as an
exclusion ellipse about −1 in the Nichols plane of L_i = 1/S_ii − 1, (∠(−L_i)/45°)² + (20 log|L_i| / 6 dB)² ≥ 1, which
contains the 6 dB / 45° cross, and the disk margin as α μ(S − I/2) ≤ 1 with μ bounded above by D S D⁻¹, D the
Osborne balancing of |S − I/2|). The objective is the effort: sensor noise (each signal's in proportion to its
median response to the commands) to the surface commands, S T K N; S = (I + T K P_s)⁻¹ at the surfaces.

This is the structured multi-model H∞ approach of Apkarian & Noll (``hinfstruct``/``systune``, IEEE TAC 2006) with
the requirements themselves as the hard constraints: the eigenvalue and frequency-point constraints are the
max-functions' branches, handled by a quadratic penalty ρ Σ max(0, g_i)² whose weight grows over the stages (a
continuation; each stage is L-BFGS-B warm-started from the last). Gradients are exact: eigenvalue sensitivities
dλ_i = w_i dA x_i from the right eigenvectors X of the closed loop and the rows w_i of X⁻¹, and at each frequency
dS = −S T dK P_s S with the singular vectors of the largest singular value for μ, chained to the channels'
parameters (log frequencies and logit of ζ_b of the sections, the blends). Closed-loop modes are identified with
open-loop aeroelastic modes by participation factors (Hungarian assignment, :mod:`asefcs.analysis.modes`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment, minimize

from ..analysis.modes import damping_ratio
from .mimo import MimoPlant, descent_shares, modal_design_plant
from .mimocheck import MimoRequirements
from .structured import Layout, ModalChannels, section_log_derivatives

#: Internal margins over the requirements: relative damping, dB, degrees, relative disk margin, share of the loss tolerance.
_DAMPING_SLACK, _GM_SLACK_DB, _PM_SLACK_DEG, _DISK_SLACK, _LOSS_SHARE = 0.03, 0.3, 1.5, 0.03, 0.6
#: A closed-loop pole not assigned to an aeroelastic mode must reach that mode's damping when |λ| is within the first
#: relative distance of the mode's |λ|, less beyond, nothing from the second on (:func:`_bump`).
_NEAR = (0.04, 0.12)
#: Least distance of a closed-loop pole from the jω axis, relative to the targets' ω.
_STABILITY_MARGIN = 1e-6
#: Weight of the balance between each channel's sensor and command blend norms (their product is what matters).
_BALANCE = 1e-3
#: Points of the frequency grid about each lightly damped pole, of its base, and of the structural band.
_PER_POLE, _GRID_POINTS, _BAND_POINTS = 15, 250, 250
#: Osborne balancing sweeps of the μ upper bound.
_OSBORNE_SWEEPS = 6
_DB = 20.0 / math.log(10.0)
#: The value of J where it cannot be evaluated.
_OUT_OF_REACH = 1e30


@dataclass
class _Point:
    """What one design point's constraints need, computed once."""

    plant: MimoPlant
    grid: np.ndarray
    weights: np.ndarray
    P: np.ndarray
    targets: dict[int, float]
    open_damping: np.ndarray
    matrices: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    coordinates: np.ndarray
    pairs: np.ndarray
    plant_modes: np.ndarray
    floor: float
    shift_modes: np.ndarray
    shift_loops: np.ndarray
    shift_disk: np.ndarray
    g_modes: np.ndarray | None = None
    g_loops: np.ndarray | None = None
    g_disk: np.ndarray | None = None

    def rescale_losses(self, factor: float) -> None:
        """The shifts of the loss constraints in a new unit (``factor`` = old unit / new unit)."""
        losses = np.ones(self.shift_modes.size, dtype=bool)
        losses[list(self.targets)] = False
        self.shift_modes = np.where(losses, self.shift_modes * factor, self.shift_modes)

    def update_shifts(self) -> None:
        """μ ← max(0, g + μ) from the constraint values of the last evaluation (method of multipliers)."""
        self.shift_modes = np.maximum(0.0, self.g_modes)
        self.shift_loops = np.maximum(0.0, self.g_loops)
        self.shift_disk = np.maximum(0.0, self.g_disk)


class Problem:
    """J(x) = effort / effort at the seed + ρ Σ max(0, g_i)² over every design point, and its gradient (module docstring)."""

    def __init__(self, plants: Sequence[MimoPlant], requirements: MimoRequirements, layout: Layout, grid_points: int = _GRID_POINTS):
        self.layout, self.requirements = layout, requirements
        # sensor noise of each signal in proportion to its typical (median) response to the commands at the first point
        self.noise = np.median(np.linalg.norm(plants[0].response(plants[0].frequency_grid(points=grid_points)), axis=2), axis=0)
        self.rho, self.effort_scale, self.share = 1.0, 1.0, 1.0
        r = requirements
        self.zeta_req = {name: zeta * (1.0 + _DAMPING_SLACK) for name, zeta in r.targets}
        self.gm, self.pm = r.gain_margin_db + _GM_SLACK_DB, math.radians(r.phase_margin_deg + _PM_SLACK_DEG)
        self.alpha = r.disk_margin * (1.0 + _DISK_SLACK)
        # every damping constraint in units of the least target damping: missing a target, losing damping, a poorly
        # damped new pole weigh alike
        self.zeta_unit = min(zeta for _, zeta in r.targets)
        self.loss_unit = self.zeta_unit
        self.omega_ref = min(abs(p.mode_by_structure(n).eigenvalue) for p in plants for n in r.target_names)
        self.points = [self._point(p, grid_points) for p in plants]
        self.active = list(range(len(self.points)))
        self.evaluations = 0
        self.pool: ThreadPoolExecutor | None = None

    def _point(self, plant: MimoPlant, grid_points: int) -> _Point:
        # the structural band once more, densely: the peaks of S move with the closed-loop poles
        omegas = [abs(m.eigenvalue) for m in plant.open_loop.aeroelastic_modes]
        band = np.geomspace(0.8 * min(omegas), 1.25 * max(omegas), _BAND_POINTS)
        grid = np.union1d(plant.frequency_grid(points=grid_points, per_pole=_PER_POLE), band)
        aero = plant.open_loop.aeroelastic_modes
        matrices, coordinates, others = modal_design_plant(plant)
        blocks = np.flatnonzero(np.diag(matrices[0], 1))
        floor = min([zeta for _, zeta in self.requirements.targets] + [damping_ratio(lam) for lam in others])
        targets = {plant.mode_by_structure(name).index - 1: self.zeta_req[name] for name in self.requirements.target_names}
        return _Point(
            plant=plant,
            grid=grid,
            weights=np.gradient(grid),
            P=plant.surface_response(grid),
            targets=targets,
            open_damping=np.array([m.damping for m in aero]),
            matrices=matrices,
            coordinates=coordinates,
            pairs=np.column_stack([blocks, blocks + 1]),
            plant_modes=np.array([m.eigenvalue for m in aero]),
            floor=floor,
            shift_modes=np.zeros(len(aero)),
            shift_loops=np.zeros((grid.size, plant.allocation.shape[0])),
            shift_disk=np.zeros(grid.size),
        )

    def __call__(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """J and its gradient; a point where the closed loop is singular (a step of the line search too far) is
        worth :data:`_OUT_OF_REACH`, which makes the search step back."""
        self.evaluations += 1
        try:
            with np.errstate(over="raise", divide="raise", invalid="raise", under="ignore"):
                return self._value(x)
        except (np.linalg.LinAlgError, FloatingPointError):
            return _OUT_OF_REACH, np.zeros_like(x)

    def _value(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        channels = self.layout.channels(x)
        A_k, B_k, C_k, _ = channels.matrices()
        total, G_A, G_B, G_C = 0.0, np.zeros_like(A_k), np.zeros_like(B_k), np.zeros_like(C_k)
        points = [self.points[i] for i in self.active]
        # the eigenvalue and the frequency terms of every point are independent: numpy's eig, inv and svd release the GIL
        tasks = [(self._eigen_terms, (p, A_k, B_k, C_k)) for p in points] + [(self._frequency_terms, (p, channels)) for p in points]
        if self.pool is None:
            results = [task(*args) for task, args in tasks]
        else:
            results = [f.result() for f in [self.pool.submit(task, *args) for task, args in tasks]]
        for value, g_a, g_b, g_c in results[: len(points)]:
            total += value
            G_A += g_a
            G_B += g_b
            G_C += g_c
        H_parts = []
        for point, (value, H, f) in zip(points, results[len(points) :]):
            total += value
            H_parts.append((point, H, f))
        grad = self._chain(x, channels, G_A, G_B, G_C, H_parts)
        value, g = self._balance(x)
        return total + value, grad + g

    def effort(self, x: np.ndarray) -> float:
        channels = self.layout.channels(x)
        return sum(self._frequency_terms(self.points[i], channels, effort_only=True)[0] for i in self.active)

    # -- constraints on the closed-loop eigenvalues -------------------------------------------------
    def _eigen_terms(self, point: _Point, A_k, B_k, C_k):
        A_p, B_p, C_p, D_p = point.matrices
        n_p = A_p.shape[0]
        A = np.block([[A_p, B_p @ C_k], [-B_k @ C_p, A_k - B_k @ D_p @ C_k]])
        lam, vr = np.linalg.eig(A)
        keep = np.flatnonzero(lam.imag >= 0.0)
        W = np.linalg.inv(vr)[keep]  # left eigenvectors as rows, W X = I
        lam, X = lam[keep], vr[:, keep]
        # descent from the open-loop modes, as the check identifies them (mimo.closed_loop_modes), in complex modal
        # coordinates c = (z₁ − i z₂)/2 of each pair, left components ŵ = w₁ + i w₂
        z, wz = X[:n_p], W[:, :n_p]
        first, second = point.pairs[:, 0], point.pairs[:, 1]
        coordinates, left = z.astype(complex), wz.astype(complex)
        coordinates[first] = 0.5 * (z[first] - 1j * z[second])
        coordinates[second] = 0.5 * (z[first] + 1j * z[second])
        left[:, first] = wz[:, first] + 1j * wz[:, second]
        left[:, second] = wz[:, first] - 1j * wz[:, second]
        rest = np.sum(np.abs(X[n_p:] * W[:, n_p:].T), axis=0)
        share = descent_shares(coordinates, left, point.coordinates, rest)
        rows, cols = linear_sum_assignment(share, maximize=True)
        owned = np.empty(point.coordinates.shape[0], dtype=int)
        owned[rows] = cols
        coef = np.zeros(lam.size, dtype=complex)
        value = 0.0
        zeta = np.array([damping_ratio(complex(v)) for v in lam])
        r = np.abs(lam)
        dzeta = np.where(r > 0.0, (-(lam.imag**2) - 1j * lam.real * lam.imag) / np.maximum(r, 1e-300) ** 3, 0.0)  # ζ_x − i ζ_y

        def add(index, g, dg) -> None:
            nonlocal value
            g = np.maximum(g, 0.0)
            value += self.rho * float(np.sum(g * g))
            np.add.at(coef, index, 2.0 * self.rho * g * dg)

        unit = self.zeta_unit
        wanted = np.empty(owned.size)
        g_modes = np.empty(owned.size)
        for k, col in enumerate(owned):
            zeta_open = point.open_damping[k]
            if k in point.targets:
                scale, wanted[k] = unit, zeta_open + self.share * (point.targets[k] - zeta_open)
            else:
                scale, wanted[k] = self.loss_unit, zeta_open - _LOSS_SHARE * self.requirements.allowed_loss(zeta_open)
            g_modes[k] = (wanted[k] - zeta[col]) / scale + point.shift_modes[k]
            add(np.array([col]), np.array([g_modes[k]]), np.array([-dzeta[col] / scale]))
        point.g_modes = g_modes
        # the other complex poles: at least the floor, and near an aeroelastic mode (|λ| within _NEAR of it) at least
        # what that mode must reach, so that a pole the assignment gives to a mode or takes from it has about the same
        # constraint either way (coalescing mode and compensator poles must both be damped)
        others = np.setdiff1d(np.flatnonzero(lam.imag > 0.0), owned)
        open_r = np.abs(point.plant_modes)
        ratio = r[others, None] / open_r[None, :] - 1.0
        bump, slope = _bump(ratio)
        levels = bump * wanted[None, :]
        nearest = np.argmax(levels, axis=1) if levels.size else np.zeros(0, dtype=int)
        level = levels[np.arange(others.size), nearest] if levels.size else np.zeros(0)
        floor = np.maximum(point.floor, level)
        raised = level > point.floor
        d_level = np.where(raised, slope[np.arange(others.size), nearest] * wanted[nearest] / open_r[nearest], 0.0)
        d_abs = np.conj(lam[others]) / np.maximum(r[others], 1e-300)  # d|λ| = Re(conj(λ)/|λ| dλ)
        add(others, (floor - zeta[others]) / unit, (d_level * d_abs - dzeta[others]) / unit)
        every = np.arange(lam.size)
        add(every, (lam.real / self.omega_ref + _STABILITY_MARGIN) / unit, np.full(lam.size, 1.0 / (self.omega_ref * unit)))
        Wc = W * coef[:, None]
        Wp, Wk, Xp, Xk = Wc[:, :n_p], Wc[:, n_p:], X[:n_p], X[n_p:]
        R = Wp @ B_p - Wk @ B_k @ D_p
        M = -(C_p @ Xp + D_p @ C_k @ Xk)
        return value, np.real(Wk.T @ Xk.T), np.real(Wk.T @ M.T), np.real(R.T @ Xk.T)

    # -- constraints and effort on the frequency grid -----------------------------------------------
    def _frequency_terms(self, point: _Point, channels: ModalChannels, effort_only: bool = False):
        s = 1j * point.grid
        T, P = point.plant.allocation, point.P
        f = np.array([section.response(s) for section in channels.sections])
        K = np.einsum("jw,ju,jy->wuy", f, channels.command_blends, channels.sensor_blends)
        TK = T[None] @ K
        n_s = T.shape[0]
        eye = np.eye(n_s)[None]
        S = np.linalg.inv(eye + TK @ P)
        noise = self.noise
        X = S @ TK * noise[None, None, :]
        effort = float(np.sum(point.weights * np.sum(np.abs(X) ** 2, axis=(1, 2)))) / self.effort_scale
        if effort_only:
            return effort, None, f
        value = effort
        N = np.diag(noise)[None]
        ST = S @ T[None]
        H = 2.0 * (point.weights / self.effort_scale)[:, None, None] * ((N - P @ X) @ np.conj(np.swapaxes(X, 1, 2)) @ ST)
        G = np.zeros_like(S)
        # loop at a time: the Nichols ellipse about −1 of L_i = 1/S_ii − 1
        Sd = np.diagonal(S, axis1=1, axis2=2)
        z = np.log(1.0 - 1.0 / Sd)
        g = 1.0 - (z.imag / self.pm) ** 2 - (_DB * z.real / self.gm) ** 2 + point.shift_loops
        point.g_loops = g
        active = g > 0.0
        if np.any(active):
            value += self.rho * float(np.sum(g[active] ** 2))
            w_e = 2.0 * _DB**2 * z.real / self.gm**2 + 2j * z.imag / self.pm**2
            q = np.where(active, -2.0 * self.rho * g * w_e / np.conj(Sd * (Sd - 1.0)), 0.0)
            G[:, np.arange(n_s), np.arange(n_s)] += q
        # disk margin: α μ(S − I/2) ≤ 1, μ ≤ σ̄(D M D⁻¹)
        M = S - 0.5 * eye
        d = _osborne(M)
        Mt = d[:, :, None] * M / d[:, None, :]
        u, sv, vh = np.linalg.svd(Mt)
        g = self.alpha * sv[:, 0] - 1.0 + point.shift_disk
        point.g_disk = g
        active = g > 0.0
        if np.any(active):
            value += self.rho * float(np.sum(g[active] ** 2))
            outer = np.einsum("wi,wj->wij", u[:, :, 0], vh[:, 0, :])  # u vᴴ
            G += np.where(active, 2.0 * self.rho * g * self.alpha, 0.0)[:, None, None] * (d[:, :, None] * outer / d[:, None, :])
        H += -(P @ S @ np.conj(np.swapaxes(G, 1, 2)) @ ST)
        return value, H, f

    # -- the chain rule to the channels' parameters -------------------------------------------------
    def _chain(self, x, channels: ModalChannels, G_A, G_B, G_C, H_parts) -> np.ndarray:
        layout = self.layout
        grads, start = [], 0
        for j, (theta, _, _) in enumerate(layout.split(x)):
            section, b, c = channels.sections[j], channels.sensor_blends[j], channels.command_blends[j]
            block = slice(start, start + section.order)
            start += section.order
            a_j, b_j, c_j, _ = section.matrices()
            g_theta = np.zeros(theta.size)
            for t in range(theta.size):
                step = np.zeros(theta.size)
                step[t] = 1e-6
                plus, minus = layout.section(theta + step, j).matrices(), layout.section(theta - step, j).matrices()
                da, db, dc = ((p - m) / 2e-6 for p, m in zip(plus[:3], minus[:3]))
                g_theta[t] = (
                    np.sum(G_A[block, block] * da) + np.sum(G_B[block] * (db @ b[None, :])) + np.sum(G_C[:, block] * (c[:, None] @ dc))
                )
            g_b = G_B[block].T @ b_j[:, 0]
            g_c = G_C[:, block] @ c_j[0]
            for point, H, f in H_parts:
                fj = f[j]
                g_c = g_c + np.real(np.einsum("w,wyu,y->u", fj, H, b))
                g_b = g_b + np.real(np.einsum("w,wyu,u->y", fj, H, c))
                bhc = np.einsum("y,wyu,u->w", b, H, c)
                g_theta = g_theta + np.real(section_log_derivatives(section, 1j * point.grid) @ (bhc * fj))
            grads += [g_theta, g_b / layout.signal_scale, g_c]
        return np.concatenate(grads)

    def _balance(self, x) -> tuple[float, np.ndarray]:
        """_BALANCE Σ_j (ln|b̂_j|² − ln|c_j|²)²: the blends' product is what acts, this fixes their ratio."""
        value, grads = 0.0, []
        for theta, b, c in self.layout.split(x):
            nb, nc = max(float(b @ b), 1e-300), max(float(c @ c), 1e-300)
            delta = math.log(nb) - math.log(nc)
            value += _BALANCE * delta * delta
            grads += [np.zeros(theta.size), 2.0 * _BALANCE * delta * 2.0 * b / nb, -2.0 * _BALANCE * delta * 2.0 * c / nc]
        return value, np.concatenate(grads)


def _bump(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(b, db/dx): 1 for |x| ≤ _NEAR[0], 0 for |x| ≥ _NEAR[1], a cos² ramp between (continuously differentiable)."""
    a, b = _NEAR
    t = np.clip((np.abs(x) - a) / (b - a), 0.0, 1.0)
    value = np.cos(0.5 * math.pi * t) ** 2
    slope = np.where((t > 0.0) & (t < 1.0), -0.5 * math.pi * np.sin(math.pi * t) / (b - a) * np.sign(x), 0.0)
    return value, slope


def _osborne(M: np.ndarray) -> np.ndarray:
    """Diagonal scalings d (n_ω x n) that balance the off-diagonal row and column norms of d M d⁻¹ (Osborne 1960); any
    d gives the upper bound μ(M) ≤ σ̄(d M d⁻¹), this one the least Frobenius norm (exact μ for 2 x 2)."""
    mag = np.abs(M) ** 2
    n = M.shape[-1]
    off = ~np.eye(n, dtype=bool)
    d = np.ones(M.shape[:2])
    for _ in range(_OSBORNE_SWEEPS):
        for i in range(n):
            scaled = mag * (d[:, :, None] / d[:, None, :]) ** 2
            row = np.sum(np.where(off[i][None], scaled[:, i, :], 0.0), axis=1)
            col = np.sum(np.where(off[:, i][None], scaled[:, :, i], 0.0), axis=1)
            ok = (row > 0.0) & (col > 0.0)
            d[:, i] = np.where(ok, d[:, i] * (col / np.where(ok, row, 1.0)) ** 0.25, d[:, i])
    return d / d[:, :1]


#: The continuation of :func:`tune`: (share of the way from the open-loop to the required target damping, unit of a loss
#: of damping relative to the least target damping, every design point or the first only).
STAGES = (
    (0.25, 1.0, False),
    (0.4, 1.0, False),
    (0.55, 1.0, False),
    (0.65, 1.0, False),
    (0.75, 1.0, False),
    (0.82, 1.0, False),
    (0.88, 1.0, False),
    (0.94, 1.0, False),
    (1.0, 1.0, False),
    (1.0, 1.0, True),
    (1.0, 0.3, True),
    (1.0, 0.3, True),
    (1.0, 0.1, True),
    (1.0, 0.1, True),
)
#: Penalty weight ρ of every stage, and the weight of the effort (1 at the seed).
RHO = 1e3
EFFORT_WEIGHT = 0.01
#: L-BFGS-B iterations per stage, and its relative tolerance on J (a stage that gains less per step has converged).
ITERATIONS = 150
FTOL = 1e-9
#: Threads evaluating the terms of J (at most the cores there are).
WORKERS = 2


def tune(
    problem: Problem, x0: np.ndarray, stages: Sequence[tuple[float, float, bool]] = STAGES, iterations: int = ITERATIONS
) -> list[np.ndarray]:
    """The continuation of the module docstring from ``x0``: one L-BFGS-B run per stage within a trust region about
    the last stage's result. The targets are raised from a share of their damping to all of it at the first design
    point (a seed for the first share has little spillover), then every point joins and the unit of a loss of damping
    is refined (weighing losses more once the path is found). After each stage the constraints' shifts are updated
    (Hestenes-Powell method of multipliers), which drives the violations to zero at the fixed penalty weight
    :data:`RHO`. Returns the result of every stage that asks all of every target's damping: near coalescing
    closed-loop poles the eigenvalue sensitivities hold in a small neighbourhood only, so a later stage can end
    worse than an earlier one, and the caller chooses by the exact check."""
    with ThreadPoolExecutor(max(1, min(WORKERS, os.cpu_count() or 1))) as pool:
        problem.pool = pool
        try:
            return _continuation(problem, x0, stages, iterations)
        finally:
            problem.pool = None


def _continuation(problem: Problem, x0: np.ndarray, stages: Sequence[tuple[float, float, bool]], iterations: int) -> list[np.ndarray]:
    problem.rho, problem.effort_scale, problem.active = 0.0, 1.0, [0]
    problem.effort_scale = max(problem.effort(x0), 1e-300) / EFFORT_WEIGHT
    x = np.asarray(x0, dtype=float)
    results = []
    for share, loss_unit, every in stages:
        unit = loss_unit * problem.zeta_unit
        for point in problem.points:
            point.rescale_losses(problem.loss_unit / unit)
        problem.active = list(range(len(problem.points))) if every else [0]
        problem.share, problem.rho, problem.loss_unit = share, RHO, unit
        result = minimize(
            problem,
            x,
            jac=True,
            method="L-BFGS-B",
            bounds=problem.layout.trust_region(x),
            options={"maxiter": iterations, "ftol": FTOL, "gtol": 1e-10},
        )
        x = result.x
        problem(x)
        for i in problem.active:
            problem.points[i].update_shifts()
        if share >= 1.0:
            results.append(x)
    return results or [x]
