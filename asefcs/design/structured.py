r"""The fixed-order MIMO compensator: modal channels, and their seeds from first-order eigenvalue perturbation.

Structure (:class:`ModalChannels`), of order n = Σ n_j ≤ 10 by default:

.. math::  K(s) = \sum_{j=1}^{m} c_j\, f_j(s)\, b_j^{\mathsf T}

one channel per target mode j: a sensor blend b_j (n_y, a real combination of the fed-back signals), a
command blend c_j (n_u, a real combination of the input mixes) and a SISO section f_j of order n_j with unit
gain, the band-pass with a washout zero and lead/lag sections of the SISO design
(:class:`~asefcs.design.compensator.BandPassLeadLag`, k = 1). K is stable, strictly proper and has no
steady-state gain (no feedback of steady or manoeuvre accelerations) by construction; it is realised
as the block-diagonal of the channels' series realisations, never as polynomials.

Seeds (:func:`seed_channels`): for target j with eigenvalue λ_j of the loop plant P, right and left
eigenvectors x_j, y_j, the output direction v_j = C x_j (n_y) and the input direction w_j = y_j B (n_u),
the loop moves λ_j by Δλ_j ≈ −w_j K(λ_j) v_j (Eq. 14-16 applied to P). The blends of channel j are the real
directions that see (excite) mode j most once the directions of the other targets are projected out:
the mode shapes of lightly damped structural modes are real up to one phase, so with as many
independent signals as target modes the channel for j leaves the other targets where they are
(modal filtering). The section's phase at λ_j and its gain make Δλ_j = −Δζ_j |λ_j| (a pure leftward shift
to the target damping), the phase split between the band-pass's detuning and the lead/lag sections as
in :mod:`asefcs.design.automatic`.

Parameters (:class:`Layout`): the vector the tuner (:mod:`asefcs.design.mimotune`) moves, with ∂ ln f/∂θ of each
section (:func:`section_log_derivatives`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from ..analysis.modes import modal_decomposition
from .compensator import ZETA_B_RANGE, BandPassLeadLag, lead_lag_pair

#: Order of each channel by default, and the most states of a compensator by default.
CHANNEL_ORDER = 5
MAX_DEFAULT_ORDER = 10
#: Directions of other targets with a singular value below this fraction of the largest are not projected out.
_PROJECTION_THRESHOLD = 0.3
#: Largest effect of a channel on the other targets, relative to its effect on its own, that counts as decoupled.
_CROSS_COUPLING = 0.1
#: Lead/lag sections of a seed are centred from ω_t / this to ω_t times this.
_CENTRE_SPREAD = 1.3
#: Trust region of a stage of :func:`asefcs.design.mimotune.tune`: on the sections' log-parameters, and on the blends relative to their norms.
_LOG_STEP, _BLEND_STEP = 0.7, 0.5


@dataclass(frozen=True, eq=False)
class ModalChannels:
    """K(s) of the module docstring: ``sections`` (unit gain), ``sensor_blends`` (m x n_y, per unit of each signal)
    and ``command_blends`` (m x n_u, rad)."""

    sections: tuple[BandPassLeadLag, ...]
    sensor_blends: np.ndarray
    command_blends: np.ndarray

    @property
    def order(self) -> int:
        return sum(s.order for s in self.sections)

    @property
    def n_u(self) -> int:
        return self.command_blends.shape[1]

    @property
    def n_y(self) -> int:
        return self.sensor_blends.shape[1]

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D): block diagonal A of the sections, B rows B_j b_jᵀ, C columns c_j C_j, D = 0."""
        n = self.order
        A, B, C = np.zeros((n, n)), np.zeros((n, self.n_y)), np.zeros((self.n_u, n))
        start = 0
        for section, b, c in zip(self.sections, self.sensor_blends, self.command_blends):
            a_j, b_j, c_j, _ = section.matrices()
            block = slice(start, start + section.order)
            A[block, block] = a_j
            B[block] = b_j @ b[None, :]
            C[:, block] = c[:, None] @ c_j
            start += section.order
        return A, B, C, np.zeros((self.n_u, self.n_y))

    def state_space(self, inputs: Sequence[str] | None = None, outputs: Sequence[str] | None = None) -> control.StateSpace:
        return control.ss(
            *self.matrices(),
            inputs=list(inputs) if inputs is not None else None,
            outputs=list(outputs) if outputs is not None else None,
            states=[f"comp.x{i}" for i in range(self.order)],
            name="comp",
        )

    def response(self, s: np.ndarray) -> np.ndarray:
        """K(s) (n_s x n_u x n_y) at complex ``s``."""
        f = np.array([section.response(s) for section in self.sections])  # (m, n_s)
        return np.einsum("js,ju,jy->suy", f, self.command_blends, self.sensor_blends)

    def to_json(self, output_labels: Sequence[str], input_labels: Sequence[str]) -> list[dict]:
        return [
            {
                "order": section.order,
                "band_pass_omega_rad_s": section.omega_b,
                "band_pass_zeta": section.zeta_b,
                "lead_lag_zeros_rad_s": list(section.a),
                "lead_lag_poles_rad_s": list(section.b),
                "sensor_blend": dict(zip(output_labels, map(float, b))),
                "command_blend": dict(zip(input_labels, map(float, c))),
            }
            for section, b, c in zip(self.sections, self.sensor_blends, self.command_blends)
        ]


def channel_orders(order: int, channels: int) -> tuple[int, ...]:
    """``order`` states split over ``channels`` channels as evenly as possible (the first ones one more)."""
    base, extra = divmod(order, channels)
    return tuple(base + (1 if j < extra else 0) for j in range(channels))


def default_order(channels: int) -> int:
    """:data:`CHANNEL_ORDER` per channel, at most :data:`MAX_DEFAULT_ORDER` in all (and at least 2 per channel)."""
    return max(2 * channels, min(CHANNEL_ORDER * channels, MAX_DEFAULT_ORDER))


@dataclass(frozen=True)
class TargetDirections:
    """A target mode of the loop plant: its eigenvalue λ, output direction v = C x (n_y) and input direction w = y B (n_u)."""

    eigenvalue: complex
    output_direction: np.ndarray
    input_direction: np.ndarray


def target_directions(plant: control.StateSpace, eigenvalues: Sequence[complex]) -> list[TargetDirections]:
    """The directions of the module docstring for the poles of ``plant`` nearest ``eigenvalues``."""
    lam, X, Y = modal_decomposition(np.asarray(plant.A, dtype=float))
    out = []
    for target in eigenvalues:
        j = int(np.argmin(np.abs(lam - target)))
        out.append(TargetDirections(complex(lam[j]), np.asarray(plant.C) @ X[:, j], Y[j] @ np.asarray(plant.B)))
    return out


def modal_blend(direction: np.ndarray, others: Sequence[np.ndarray]) -> np.ndarray:
    """The unit real vector r maximising |rᵀ d| for ``direction`` d once the dominant real directions of ``others``
    are projected out (module docstring); without room left, the plain maximiser."""
    n = direction.size
    projector = np.eye(n)
    if others:
        basis = np.column_stack([part for d in others for part in (d.real, d.imag)]) / max(max(np.linalg.norm(d) for d in others), 1e-300)
        u, sv, _ = np.linalg.svd(basis, full_matrices=False)
        keep = u[:, sv > _PROJECTION_THRESHOLD * sv[0]] if sv.size and sv[0] > 0.0 else u[:, :0]
        if keep.shape[1] < n:
            projector = np.eye(n) - keep @ keep.T
    z = projector @ direction
    u, _, _ = np.linalg.svd(np.column_stack([z.real, z.imag]))
    r = projector @ u[:, 0]
    return r / max(np.linalg.norm(r), 1e-300)


def seed_section(lam: complex, wanted: complex, order: int, zeta_b: float, detune_share: float) -> tuple[BandPassLeadLag, complex]:
    """A unit-gain section of ``order`` whose phase at λ is that of ``wanted`` up to a sign: ``detune_share`` of the
    phase (within ±90°) from the band-pass's detuning, the rest from the lead/lag sections. Returns the section and
    the complex factor g with g·f(λ) = ``wanted`` (real up to the phase error the sections cannot reach)."""
    w_t = abs(lam.imag) or abs(lam)
    psi = math.atan2(wanted.imag, wanted.real)
    if abs(psi) > math.pi / 2:
        psi -= math.copysign(math.pi, psi)
    n_sec = order - 2
    share = detune_share if n_sec else 1.0
    t = 2.0 * zeta_b * math.tan(max(min(psi * share, 1.3), -1.3))
    omega_b = w_t * (t + math.sqrt(t * t + 4.0)) / 2.0
    rest = psi - math.atan2(omega_b**2 - w_t**2, 2.0 * zeta_b * omega_b * w_t)
    # equal phase per section, centred about ω_t at different frequencies: equal sections would stay equal under any
    # optimiser (the same gradient for each), so their freedom would be lost
    centres = w_t * np.geomspace(1.0 / _CENTRE_SPREAD, _CENTRE_SPREAD, n_sec) if n_sec > 1 else [w_t] * n_sec
    pairs = [lead_lag_pair(max(min(rest / n_sec, 1.3), -1.3), centre) for centre in centres]
    zeta = min(max(zeta_b, 1.01 * ZETA_B_RANGE[0]), 0.99 * ZETA_B_RANGE[1])
    section = BandPassLeadLag(1.0, omega_b, zeta, tuple(p[0] for p in pairs), tuple(p[1] for p in pairs))
    return section, wanted / complex(section.response(np.array([lam]))[0])


def channel_blends(target: TargetDirections, others: Sequence[TargetDirections]) -> tuple[np.ndarray, np.ndarray]:
    """(b, c) of the channel for ``target``: each blend either the plain maximiser of :func:`modal_blend` or the one with
    the ``others`` projected out, whichever pair keeps the channel's effect on the other targets below
    :data:`_CROSS_COUPLING` of its effect on its own at the largest gain |w c| |bᵀ v| (the least coupling if none does).
    Decoupling on one side suffices, and on a side whose directions are nearly parallel it costs most of the gain."""
    v, w = target.output_direction, target.input_direction
    sensors = [modal_blend(v, []), modal_blend(v, [t.output_direction for t in others])]
    commands = [modal_blend(w, []), modal_blend(w, [t.input_direction for t in others])]
    best, best_key = None, None
    for b in sensors:
        for c in commands:
            gain = abs(w @ c) * abs(b @ v)
            cross = max((abs(t.input_direction @ c) * abs(b @ t.output_direction) for t in others), default=0.0)
            ratio = cross / gain if gain > 0.0 else math.inf
            key = (ratio > _CROSS_COUPLING, ratio if ratio > _CROSS_COUPLING else -gain)
            if best_key is None or key < best_key:
                best, best_key = (b, c), key
    return best


def seed_channels(
    targets: Sequence[TargetDirections], shifts: Sequence[float], orders: Sequence[int], zeta_b: float, detune_share: float
) -> ModalChannels:
    """The seed of the module docstring: channel j moves target j left by ``shifts[j]`` (1/s), blends from
    :func:`channel_blends`. A target no input excites or no output sees gets a zero channel."""
    sections, sensor, command = [], [], []
    for j, (target, shift, order) in enumerate(zip(targets, shifts, orders)):
        b, c = channel_blends(target, [t for k, t in enumerate(targets) if k != j])
        gain = complex((target.input_direction @ c) * (b @ target.output_direction))
        wanted = shift / gain if abs(gain) > 0.0 else 1.0
        section, factor = seed_section(target.eigenvalue, wanted, order, zeta_b, detune_share)
        magnitude = abs(factor) if abs(gain) > 0.0 else 0.0
        sign = 1.0 if factor.real >= 0.0 else -1.0
        sections.append(section)
        sensor.append(b * math.sqrt(magnitude))
        command.append(sign * c * math.sqrt(magnitude))
    return ModalChannels(tuple(sections), np.array(sensor), np.array(command))


class Layout:
    """The optimisation vector of :class:`ModalChannels`: per channel the section's log(ω_b/ω_t), logit of ζ_b,
    log(a_i/ω_t), log(b_i/ω_t), then the sensor blend (each signal scaled by ``signal_scale``) and the command blend.

    :meth:`for_seed` chooses the scales so that the seed's sensor blends are as large as its command blends."""

    def __init__(self, orders: Sequence[int], omegas: Sequence[float], signal_scale: np.ndarray, n_u: int):
        self.orders, self.omegas = tuple(orders), tuple(omegas)
        self.signal_scale = np.asarray(signal_scale, dtype=float)
        self.n_y, self.n_u = self.signal_scale.size, n_u
        self.sizes = [2 * order - 2 for order in self.orders]

    @classmethod
    def for_seed(cls, seed: ModalChannels, omegas: Sequence[float]) -> Layout:
        b = np.sqrt(np.mean(seed.sensor_blends**2, axis=0))
        c = float(np.sqrt(np.mean(seed.command_blends**2)))
        scale = np.where(b > 0.0, c / np.where(b > 0.0, b, 1.0), 1.0) if c > 0.0 else np.ones_like(b)
        return cls(tuple(s.order for s in seed.sections), omegas, scale, seed.n_u)

    @property
    def size(self) -> int:
        return sum(n + self.n_y + self.n_u for n in self.sizes)

    def split(self, x: np.ndarray):
        start = 0
        for n in self.sizes:
            yield x[start : start + n], x[start + n : start + n + self.n_y], x[start + n + self.n_y : start + n + self.n_y + self.n_u]
            start += n + self.n_y + self.n_u

    def section(self, theta: np.ndarray, j: int) -> BandPassLeadLag:
        return BandPassLeadLag.from_vector(np.concatenate([[0.0], theta]), self.omegas[j], 1.0)

    def trust_region(self, x: np.ndarray) -> list[tuple[float, float]]:
        """Bounds of one stage about ``x``: ±:data:`_LOG_STEP` on the sections' parameters, each blend entry within
        :data:`_BLEND_STEP` of its blend's norm: a stage refines the last one's compensator instead of jumping to
        another basin (L-BFGS-B's first step follows the gradient as far as its line search allows)."""
        bounds = []
        for theta, b, c in self.split(np.asarray(x, dtype=float)):
            bounds += [(t - _LOG_STEP, t + _LOG_STEP) for t in theta]
            for blend in (b, c):
                step = _BLEND_STEP * max(float(np.linalg.norm(blend)), 1e-12)
                bounds += [(v - step, v + step) for v in blend]
        return bounds

    def channels(self, x: np.ndarray) -> ModalChannels:
        parts = list(self.split(np.asarray(x, dtype=float)))
        return ModalChannels(
            tuple(self.section(theta, j) for j, (theta, _, _) in enumerate(parts)),
            np.array([b / self.signal_scale for _, b, _ in parts]),
            np.array([c for _, _, c in parts]),
        )

    def to_vector(self, channels: ModalChannels) -> np.ndarray:
        out = []
        for j, (section, b, c) in enumerate(zip(channels.sections, channels.sensor_blends, channels.command_blends)):
            out += [section.to_vector(self.omegas[j])[1:], b * self.signal_scale, c]
        return np.concatenate(out)


def section_log_derivatives(section: BandPassLeadLag, s: np.ndarray) -> np.ndarray:
    """∂ ln f / ∂θ (n_θ x n_s) of a unit-gain section f at ``s`` for the parameters θ of :class:`Layout`."""
    w, z = section.omega_b, section.zeta_b
    den = s * s + 2.0 * z * w * s + w * w
    frac = (z - ZETA_B_RANGE[0]) / (ZETA_B_RANGE[1] - ZETA_B_RANGE[0])
    rows = [
        1.0 - w * (2.0 * z * s + 2.0 * w) / den,
        (1.0 / z - 2.0 * w * s / den) * (ZETA_B_RANGE[1] - ZETA_B_RANGE[0]) * frac * (1.0 - frac),
    ]
    rows += [a / (s + a) for a in section.a]
    rows += [-b / (s + b) for b in section.b]
    return np.array(rows)
