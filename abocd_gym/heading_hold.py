"""An inner heading loop on a compass with a bounded error: the disturbed heading, held.

The unicycle's physical heading is continuous and disturbed, ``th_dot = omega + w3 + c(t)``
with ``|w3| <= d3``. A compass (an IMU's heading) reads it with an error ``|e| <= eps``, and an
inner proportional loop steers the heading towards a *reference* ``th_ref`` that turns at the
commanded ``omega``: ``c = -k (th + e - th_ref)``. The heading error ``delta = th - th_ref``
then obeys ``delta_dot = w3 - k (delta + e)``, and while ``|delta| > d3 / k + eps`` its size
decreases, so

    |delta(t)| <= Delta = d3 / k + eps   for all t, once |delta(0)| <= Delta.

The position follows the physical heading, ``x_dot = v cos(th_ref + delta) + w1``; since
``|cos(a + delta) - cos(a)| <= |delta|`` (and the same for sine), the heading error acts on
the position as an extra additive disturbance of at most ``v Delta`` per coordinate. So the
controller's abstraction is the one of the quarter-turn lattice (``th_ref`` changes by whole
heading cells and carries no disturbance) with the position disturbance raised by ``v Delta``
(:meth:`HeadingHold.position_disturbance`), and it is sound for the physical robot: this is
the route "a heading sensor next to the colour, with a bounded error" of issue 24, with the
compass inside the robot rather than in the controller's observation.

:meth:`HeadingHold.step` is the environment's ground truth over one sampling period with
``w3`` and ``e`` held: ``delta`` in closed form (an exponential towards ``w3 / k - e``) and the
position's deviation from the reference arc as a midpoint sum whose every term is bounded by
``v |delta| h``, so a simulated step never leaves the abstraction's bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

Array = np.ndarray


@dataclass(frozen=True)
class HeadingHold:
    """The inner loop: ``gain`` ``k`` (1/s), the compass error bound ``compass_error`` (rad)."""

    gain: float
    compass_error: float
    substeps: int = 16

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"heading_hold gain must be a positive number, got {self.gain}")
        if not (math.isfinite(self.compass_error) and self.compass_error >= 0):
            raise ValueError(
                f"heading_hold compass_error must be a number >= 0, got {self.compass_error}"
            )
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"heading_hold substeps must be >= 1, got {self.substeps}")

    @classmethod
    def of(cls, spec: Any) -> HeadingHold | None:
        """From ``None``, a :class:`HeadingHold` or a dict with ``gain`` and ``compass_error``
        (the ``heading_hold=`` keyword of :class:`abocd_gym.envs.tiles.TilesEnv`; layout files
        do not take it)."""
        if spec is None or isinstance(spec, HeadingHold):
            return spec
        if not isinstance(spec, dict):
            raise ValueError(
                f"heading_hold must be a table with gain and compass_error, got {spec!r}"
            )
        unknown = sorted(set(spec) - {"gain", "compass_error", "substeps"})
        missing = sorted({"gain", "compass_error"} - set(spec))
        if unknown or missing:
            raise ValueError(
                f"heading_hold takes gain, compass_error (and substeps); "
                f"unknown: {unknown or 'none'}, missing: {missing or 'none'}"
            )
        try:
            return cls(
                float(spec["gain"]), float(spec["compass_error"]), int(spec.get("substeps", 16))
            )
        except (TypeError, ValueError) as exc:
            raise ValueError(f"heading_hold: {exc}") from None

    def bound(self, heading_disturbance: float) -> float:
        """``Delta = d3 / k + eps``: the heading error the loop keeps (rad)."""
        return float(heading_disturbance) / self.gain + self.compass_error

    def position_disturbance(self, speed: float, heading_disturbance: float) -> float:
        """``|v| Delta``: what the heading error adds to each position disturbance bound."""
        return abs(float(speed)) * self.bound(heading_disturbance)

    def step(
        self, theta_ref: float, u: Array, tau: float, delta: float, w3: float, error: float
    ) -> tuple[Array, float]:
        """One sampling period from reference heading ``theta_ref`` and heading error ``delta``
        under input ``u = (v, omega)``, heading disturbance ``w3`` and compass error ``error``
        (both held): the position's deviation from the reference arc (2,) and the new error."""
        v, om = float(u[0]), float(u[1])
        k = self.gain
        target = w3 / k - error  # delta_dot = -k (delta - target)
        n = int(self.substeps)
        t = (np.arange(n) + 0.5) * (tau / n)
        d = target + (delta - target) * np.exp(-k * t)
        a = theta_ref + om * t
        dev = np.array(
            [
                (v * (np.cos(a + d) - np.cos(a))).sum() * (tau / n),
                (v * (np.sin(a + d) - np.sin(a))).sum() * (tau / n),
            ]
        )
        return dev, float(target + (delta - target) * math.exp(-k * tau))


def hold_disturbance(
    hold: HeadingHold | None, speed: float, disturbance: Array
) -> tuple[float, ...]:
    """The abstraction's disturbance bounds: ``disturbance`` itself without a loop; with one,
    the position bounds raised by ``|v| Delta`` and none on the (lattice) heading."""
    d = [float(v) for v in disturbance]
    if hold is None:
        return tuple(d)
    extra = hold.position_disturbance(speed, d[2])
    return (d[0] + extra, d[1] + extra, 0.0)
