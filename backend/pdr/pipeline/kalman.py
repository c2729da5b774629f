"""The one-state heading filter (section 3.4, eqs. 3.2-3.3 with 2.22-2.26).

Motion model φ_k = φ_{k−1} + Δt·ω_k + v (eq. 3.2): F = 1, G = Δt, the gyro rate as control
input. Measurement z_k = φ_k + w (eq. 3.3): H = 1, the compass heading. The same math as
pure functions and as a small stateful object, as filterpy does.
"""

from __future__ import annotations

from dataclasses import dataclass


def predict(x: float, p: float, u: float, q: float) -> tuple[float, float]:
    """Prediction with F = 1: x⁻ = x + u (eq. 2.22, u = G·ω = Δψ_gyro), P⁻ = P + Q (eq. 2.23)."""
    return x + u, p + q


def update(x: float, p: float, z: float, r: float) -> tuple[float, float, float]:
    """Update with H = 1: gain (eq. 2.24), state (eq. 2.25), covariance (eq. 2.26)."""
    # K = P⁻ Hᵀ (H P⁻ Hᵀ + R)⁻¹ (eq. 2.24)
    k = p / (p + r)
    # x = x⁻ + K (z − H x⁻) (eq. 2.25)
    x_new = x + k * (z - x)
    # P = (I − K H) P⁻ (eq. 2.26)
    return x_new, (1.0 - k) * p, k


@dataclass
class HeadingFilter:
    """Heading state (rad) and its variance (rad²)."""

    x: float
    p: float
    gain: float = 0.0

    def predict(self, delta_gyro: float, q: float) -> None:
        self.x, self.p = predict(self.x, self.p, delta_gyro, q)

    def update(self, z: float, r: float) -> None:
        self.x, self.p, self.gain = update(self.x, self.p, z, r)
