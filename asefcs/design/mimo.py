r"""The MIMO feedback loop on the ROM: several surface mixes in, several IMU signals out, at one design point.

The loop plant
--------------
From the commands c (rad, n_u of them, one per input mix of Eq. 17) to the fed-back signals y (n_y IMU
signals or mixes of them):

.. math::  P(s) = M_y\,\bigl[S Z (sI - N)^{-1} G + S D\bigr]\,K_h\,T\;h(s), \qquad h(s) = \mathrm{Act}(s)\,e^{-\tau s}

with the symbols of :mod:`asefcs.design.loop`: T = Mᵀ(M Mᵀ)⁻¹ the allocation of the stacked input
mixes (:func:`asefcs.fcs.mixer.mixer`), M_y the output mixes, K_h the hinge stiffness. Every surface
has the same actuator and the same sampled delay τ (1.5 sample times, Padé), so h(s) is scalar and
commutes with T: the state space carries one actuator and one delay per command (state order: q of
Eq. 8, then per command its actuator and delay states), which gives the same input-output map as one
per surface (the surfaces' other actuator states are stable and unobservable).

The loop is broken at the **surfaces** for the margins (:mod:`asefcs.design.mimocheck`): the
surface-level plant P_s(s) = M_y [S Z (sI − N)⁻¹ G_s + S D_s] K_h,s h(s) (n_y x n_s, the n_s surfaces the
mixes move) with P = P_s T, so that the loop at the actuator inputs is L_s = T K P_s (n_s x n_s).
Its frequency response is computed from the modal decomposition of N (Eq. 14): ``C X_N`` diag(1/(jω − λ))
``Y_N G`` costs O(n) per frequency.

Negative feedback as in Fig. 7 and docs/fcs.md: c = K(s)(r − y); the closed loop of
:func:`closed_loop` has the states [q, actuators and delays, compensator].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from ..analysis.modes import OpenLoopAnalysis, damping_ratio, modal_decomposition, open_loop_analysis
from ..errors import ConfigError
from ..fcs.actuators import actuator as actuator_by_name
from ..fcs.mixer import mixer
from ..rom.model import AeroelasticSystem, control_labels
from .compensator import as_state_space
from .loop import hinge_stiffness_of, pade_delay


@dataclass(frozen=True, eq=False)
class MimoPlant:
    """The loop plant P(s) of the module docstring at one design point, with the ROM's open-loop modes.

    ``allocation`` T (n_s x n_u) maps the commands to the ``surfaces`` the mixes move, ``output_rows``
    M_y (n_y x IMU signals); ``structural_states`` are (u̇_k, u_k) of ``plant``'s states per structural mode.
    """

    system: AeroelasticSystem
    plant: control.StateSpace
    actuator: control.StateSpace
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    output_labels: tuple[str, ...]
    output_rows: np.ndarray
    surfaces: tuple[str, ...]
    allocation: np.ndarray
    hinge_stiffness: np.ndarray
    open_loop: OpenLoopAnalysis
    structural_states: tuple[tuple[int, int], ...]
    delay: float
    _modal: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    _surface: tuple
    _channel: tuple
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def n_u(self) -> int:
        return len(self.inputs)

    @property
    def n_y(self) -> int:
        return len(self.outputs)

    @property
    def condition(self):
        return self.system.condition

    def loop_modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(λ, V, V⁻¹, the index in λ of each aeroelastic mode's eigenvalue): the modal decomposition of the loop plant,
        computed once (every check and the residues of :mod:`asefcs.design.mimocheck` reuse it)."""
        if "loop_modes" not in self._cache:
            lam, V = np.linalg.eig(np.asarray(self.plant.A, dtype=float))
            aero = np.array([int(np.argmin(np.abs(lam - m.eigenvalue))) for m in self.open_loop.aeroelastic_modes])
            self._cache["loop_modes"] = (lam, V, np.linalg.inv(V), aero)
        return self._cache["loop_modes"]

    def mode_by_structure(self, structural_name: str):
        """The aeroelastic mode of this point that came from the structural mode ``structural_name``."""
        return next(m for m in self.open_loop.aeroelastic_modes if m.structural_name == structural_name)

    def channel_response(self, omega: np.ndarray) -> np.ndarray:
        """h(jω) = Act(jω) e^{−jωτ} (Padé) of every command channel, (n_ω,) complex."""
        return modal_response(self._channel, omega)[:, 0, 0]

    def surface_response(self, omega: np.ndarray) -> np.ndarray:
        """P_s(jω) (n_ω x n_y x n_s) of the module docstring."""
        lam, left, right, feedthrough = self._modal
        s = 1j * np.asarray(omega, dtype=float)
        rom_part = np.einsum("yk,wk,ks->wys", left, 1.0 / (s[:, None] - lam[None, :]), right) + feedthrough[None]
        return rom_part * self.channel_response(omega)[:, None, None]

    def response(self, omega: np.ndarray) -> np.ndarray:
        """P(jω) = P_s(jω) T (n_ω x n_y x n_u)."""
        return self.surface_response(omega) @ self.allocation

    def surface_plant(self) -> control.StateSpace:
        """P_s(s) as a state space: n_s surface commands, each through its own actuator and delay, to the n_y outputs."""
        g_surface, c_g, d_surface, channel = self._surface
        return control.ss(*_with_channels(self.system.N, g_surface, c_g, d_surface, channel), name="surface_plant")

    def frequency_grid(self, extra_poles: np.ndarray | None = None, points: int = 900, per_pole: int = 61) -> np.ndarray:
        """Log grid over the structural band and the actuator, refined about every lightly damped pole
        (those of the plant and ``extra_poles``, ``per_pole`` points each), as :meth:`asefcs.design.loop.LoopPlant.frequency_grid`."""
        omegas = [abs(m.eigenvalue) for m in self.open_loop.aeroelastic_modes if abs(m.eigenvalue) > 0.0]
        act_poles = list(np.abs(np.linalg.eigvals(np.asarray(self.actuator.A)))) if self.actuator.nstates else []
        low, high = 0.02 * min(omegas), 3.0 * max(omegas + act_poles)
        grid = [np.geomspace(low, high, points)]
        poles = np.linalg.eigvals(np.asarray(self.plant.A))
        if extra_poles is not None:
            poles = np.concatenate([poles, np.asarray(extra_poles, dtype=complex)])
        for lam in poles:
            if lam.imag > 0.0 and damping_ratio(lam) < 0.3 and low < lam.imag < high:
                grid.append(lam.imag + max(abs(lam.real), 1e-6 * abs(lam)) * np.tan(np.linspace(-1.5, 1.5, per_pole)))
        grid = np.concatenate(grid)
        return np.unique(grid[(grid >= low) & (grid <= high)])


def mimo_plant(
    system: AeroelasticSystem,
    *,
    inputs: Sequence[str],
    outputs: Sequence[str],
    actuator: str | control.StateSpace = "seventh_order",
    hinge_stiffness: float | np.ndarray | None = None,
    delay: float = 0.0,
) -> MimoPlant:
    """The loop plant of the module docstring: ``inputs`` input mixes (``"ail_left-ail_right"``), ``outputs`` IMU
    signals or mixes of them (``"nose.ay"``, ``"wingtip_left.az-wingtip_right.az"``), ``delay`` τ (s) of the
    sampled loop (:func:`asefcs.design.loop.sampled_delay`); ``hinge_stiffness`` overrides the ROM's."""
    rom = system.rom
    inputs, outputs = _unique(inputs, "input"), _unique(outputs, "output")
    act = actuator_by_name(actuator) if isinstance(actuator, str) else as_state_space(actuator, field="actuator")
    k_h = hinge_stiffness_of(rom, hinge_stiffness)
    mix_in = mixer(inputs, rom.input_names, field="input", kind="surface")
    mix_out = mixer(outputs, rom.output_names, field="output")
    if not (math.isfinite(delay) and delay >= 0.0):
        raise ConfigError(f"expected a delay of zero or more seconds, got {delay!r}", field="delay")
    used = [i for i in range(rom.n_i) if np.any(mix_in.rows[:, i] != 0.0)]
    allocation = mix_in.allocation[used, :]
    sel = system.imu_selection
    c_g = mix_out.rows @ sel @ system.Z
    d_surface = mix_out.rows @ sel @ system.D[:, used] * k_h[used]
    g_surface = system.G[:, used] * k_h[used]
    # command c_j → delay → actuator → hinge moments T c of the surfaces, one channel per command
    a_a, b_a, c_a, d_a = (np.asarray(m, dtype=float) for m in (act.A, act.B, act.C, act.D))
    a_d, b_d, c_d, d_d = pade_delay(delay)
    n_a, n_d = a_a.shape[0], a_d.shape[0]
    channel = (
        np.block([[a_a, b_a @ c_d], [np.zeros((n_d, n_a)), a_d]]),
        np.vstack([b_a @ d_d, b_d]),
        np.hstack([c_a, d_a @ c_d]),
        d_a @ d_d,
    )
    labels = control_labels(system.state_names) + [
        f"{tag}{j}.x{k}" for j in range(len(inputs)) for tag, n in (("act", n_a), ("delay", n_d)) for k in range(n)
    ]
    plant = control.ss(
        *_with_channels(system.N, g_surface @ allocation, c_g, d_surface @ allocation, channel),
        inputs=control_labels(mix_in.labels),
        outputs=control_labels(mix_out.labels),
        states=control_labels(labels),
        name="mimo_plant",
    )
    lam, X, Y = modal_decomposition(system.N)
    n_w, n_m = rom.n_w, rom.n_m
    return MimoPlant(
        system=system,
        plant=plant,
        actuator=act,
        inputs=mix_in.specs,
        outputs=mix_out.specs,
        output_labels=mix_out.labels,
        output_rows=mix_out.rows,
        surfaces=tuple(rom.input_names[i] for i in used),
        allocation=allocation,
        hinge_stiffness=k_h[used],
        open_loop=open_loop_analysis(system),
        structural_states=tuple((n_w + k, n_w + n_m + k) for k in range(n_m)),
        delay=float(delay),
        _modal=(lam, c_g @ X, Y @ g_surface, d_surface),
        _surface=(g_surface, c_g, d_surface, channel),
        _channel=modal_form(*channel),
    )


def _with_channels(N, b, c, d, channel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of the ROM (N, b, c, d) driven through one copy of the channel dynamics h = (a_h, b_h, c_h, d_h)
    per input: state [q, channel 1, channel 2, ...]."""
    a_h, b_h, c_h, d_h = channel
    m, n_q = b.shape[1], N.shape[0]
    eye = np.eye(m)
    A = np.block([[N, np.kron(b, c_h)], [np.zeros((m * a_h.shape[0], n_q)), np.kron(eye, a_h)]])
    B = np.vstack([b * float(d_h[0, 0]), np.kron(eye, b_h)])
    return A, B, np.hstack([c, np.kron(d, c_h)]), d * float(d_h[0, 0])


def _unique(names: Sequence[str], field: str) -> tuple[str, ...]:
    names = (names,) if isinstance(names, str) else tuple(names)
    if not names:
        raise ConfigError(f"expected at least one {field}", field=field)
    for name in names:
        if names.count(name) > 1:
            raise ConfigError(f"{field} {name!r} is given twice", field=field)
    return names


def modal_form(A, B, C, D) -> tuple:
    """(λ, C V, V⁻¹ B, D) of A = V diag(λ) V⁻¹ when V is well conditioned (cond < 1e8), else the matrices (A, B, C, D)."""
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C, D))
    if A.shape[0] == 0:
        return (np.zeros(0, complex), np.zeros((D.shape[0], 0)), np.zeros((0, D.shape[1])), D)
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e8:
        return (lam, C @ V, np.linalg.solve(V, B), D)
    return (A, B, C, D)


def modal_response(form: tuple, omega: np.ndarray) -> np.ndarray:
    """H(jω) = C (jωI − A)⁻¹ B + D (n_ω x n_out x n_in) from :func:`modal_form`."""
    s = 1j * np.asarray(omega, dtype=float)
    first, second, third, D = form
    if first.ndim == 1:
        return np.einsum("uk,wk,ky->wuy", second, 1.0 / (s[:, None] - first[None, :]), third) + D[None]
    eye = np.eye(first.shape[0])
    return np.array([third @ np.linalg.solve(x * eye - first, second) + D for x in s])


def state_space_response(system: control.StateSpace, omega: np.ndarray) -> np.ndarray:
    """H(jω) (n_ω x n_out x n_in) of a continuous state space (:func:`modal_response`)."""
    return modal_response(modal_form(system.A, system.B, system.C, system.D), omega)


def descent_shares(coordinates: np.ndarray, left: np.ndarray, pairs: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Share of each open-loop mode in each closed-loop pole (module docstring): ``coordinates`` (n_c x n) and ``left``
    (n x n_c) the poles' right and left eigenvectors in the complex modal coordinates of the loop plant, ``pairs``
    (n_m x 2) the coordinates of λ_k and λ̄_k (the same twice for a real λ_k), ``rest`` (n,) the participation of the
    other states (the compensator's). Returns (n_m x n)."""
    part = np.abs(coordinates * left.T)
    own = part[pairs[:, 0]] + np.where((pairs[:, 1] != pairs[:, 0])[:, None], part[pairs[:, 1]], 0.0)
    return own / (part.sum(axis=0) + rest)[None, :]


def closed_loop_modes(plant: MimoPlant, closed_A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(all closed-loop eigenvalues, the closed-loop eigenvalue of each aeroelastic mode of ``plant.open_loop``) of the
    closed-loop state matrix ``closed_A`` (states [plant, compensator], :func:`closed_loop`; module docstring)."""
    lam, V, Vi, aero = plant.loop_modes()
    n_p = lam.size
    mu, X = np.linalg.eig(closed_A)
    W = np.linalg.inv(X)
    keep = np.flatnonzero(mu.imag >= 0.0)
    coordinates, left = Vi @ X[:n_p, keep], W[keep, :n_p] @ V
    conjugate = np.array([int(np.argmin(np.abs(lam - np.conj(lam[j])))) for j in aero])
    rest = np.sum(np.abs(X[n_p:, keep] * W[keep, n_p:].T), axis=0)
    share = descent_shares(coordinates, left, np.column_stack([aero, conjugate]), rest)
    rows, cols = linear_sum_assignment(share, maximize=True)
    modes = np.empty(aero.size, dtype=complex)
    modes[rows] = mu[keep][cols]
    return mu, modes


def closed_loop(plant: MimoPlant, compensator) -> control.StateSpace:
    """The loop closed with c = K(−y − n) and the commands u = c + r_u (r_u: external inputs added to the commands, n:
    sensor noise). States [plant, compensator]; inputs r_u (n_u) then n (n_y); outputs y (n_y), c (n_u), u (n_u)."""
    k = compensator
    a_p, b_p, c_p, d_p = (np.asarray(m, dtype=float) for m in (plant.plant.A, plant.plant.B, plant.plant.C, plant.plant.D))
    a_k, b_k, c_k, d_k = (np.asarray(m, dtype=float) for m in (k.A, k.B, k.C, k.D))
    n_p, n_k, n_u, n_y = a_p.shape[0], a_k.shape[0], plant.n_u, plant.n_y
    if (d_k.shape[0], d_k.shape[1]) != (n_u, n_y):
        raise ConfigError(
            f"expected a compensator of {n_u} outputs x {n_y} inputs, got {d_k.shape[0]} x {d_k.shape[1]}", field="compensator"
        )
    inv = np.linalg.inv(np.eye(n_u) + d_k @ d_p)
    # u (I + D_k D_p) = C_k x_k − D_k C_p x_p − D_k n + r
    u_x = inv @ np.hstack([-d_k @ c_p, c_k])
    u_in = inv @ np.hstack([np.eye(n_u), -d_k])
    y_x = np.hstack([c_p, np.zeros((n_y, n_k))]) + d_p @ u_x
    y_in = d_p @ u_in
    v_x, v_in = -y_x, -y_in - np.hstack([np.zeros((n_y, n_u)), np.eye(n_y)])
    A = np.block([[a_p, np.zeros((n_p, n_k))], [np.zeros((n_k, n_p)), a_k]]) + np.vstack([b_p @ u_x, b_k @ v_x])
    B = np.vstack([b_p @ u_in, b_k @ v_in])
    C = np.vstack([y_x, u_x, u_x])
    D = np.vstack([y_in, u_in - np.hstack([np.eye(n_u), np.zeros((n_u, n_y))]), u_in])
    commands = control_labels(plant.inputs)
    return control.ss(
        A,
        B,
        C,
        D,
        inputs=[f"r_{c}" for c in commands] + [f"n_{y}" for y in control_labels(plant.output_labels)],
        outputs=control_labels(plant.output_labels) + [f"c_{c}" for c in commands] + [f"u_{c}" for c in commands],
        states=list(plant.plant.state_labels) + [f"comp.x{i}" for i in range(n_k)],
        name="mimo_closed_loop",
    )


#: Modes of the loop plant faster than this times the fastest aeroelastic mode are truncated (:func:`modal_design_plant`).
FAST_MODES = 15.0


def modal_design_plant(plant: MimoPlant) -> tuple[tuple[np.ndarray, ...], np.ndarray, list[complex]]:
    """The loop plant in real modal form (Eq. 14) without its modes faster than :data:`FAST_MODES` times the fastest
    aeroelastic mode, their static response kept in D (modal truncation matched at s = 0). On the fighter these are
    the 40 quasi-steady lags of the fluid ROM, barely controllable and observable through the loop: P(jω) changes by
    1e-14 relative over 5-24 Hz and by 6e-8 anywhere, while the closed-loop eigenproblem shrinks from 152 to 112 states.

    Returns ((A, B, C, D), the two modal coordinates of each aeroelastic mode (n_m x 2, the real and imaginary part
    of its eigenvector; a real mode's twice), the eigenvalues of the modes that are not aeroelastic)."""
    p = plant.plant
    A, B, C, D = (np.asarray(m, dtype=float) for m in (p.A, p.B, p.C, p.D))
    lam, V = np.linalg.eig(A)
    Vi = np.linalg.inv(V)
    aero = [m.eigenvalue for m in plant.open_loop.aeroelastic_modes]
    limit = FAST_MODES * max(abs(x) for x in aero)
    fast = np.abs(lam) > limit
    D = D - np.real((C @ V[:, fast]) @ ((Vi[fast] @ B) / lam[fast, None]))
    columns, rows, blocks, owner = [], [], [], {}
    for j in np.flatnonzero(~fast & (lam.imag >= 0.0)):
        owner[j] = (len(columns), len(columns) + (0 if lam[j].imag == 0.0 else 1))
        if lam[j].imag == 0.0:
            columns.append(V[:, j].real)
            rows.append(Vi[j].real)
            blocks.append(np.array([[lam[j].real]]))
        else:
            columns += [V[:, j].real, V[:, j].imag]
            rows += [2.0 * Vi[j].real, -2.0 * Vi[j].imag]
            blocks.append(np.array([[lam[j].real, lam[j].imag], [-lam[j].imag, lam[j].real]]))
    T, Ti = np.column_stack(columns), np.array(rows)
    A_m = scipy.linalg.block_diag(*blocks)
    kept = list(np.flatnonzero(~fast & (lam.imag >= 0.0)))
    aero_columns = [kept[int(np.argmin([abs(lam[j] - x) for j in kept]))] for x in aero]
    others = [complex(lam[j]) for j in kept if j not in aero_columns]
    return (A_m, Ti @ B, C @ T, D), np.array([owner[j] for j in aero_columns]), others
