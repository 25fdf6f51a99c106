"""Tracking the armature's resistance in the running loop (what temperature changes).

Copper's resistance rises 0.39 %/K: from −40 to 120 °C by a factor 1.8, and with it
every voltage the law takes from the set — the dead-zone edges, the static map and the
friction in motor volts, the armature's ``R i`` term of the feed-forward. A set
commissioned at one temperature runs at another only if the law knows R now. Where the
current is measured, a still plate tells it: with the plate and the armature at rest
(``ω = 0``, ``di/dt = 0``) the motor's equation is ``u = R i``. Each window of
``window`` samples in which the angle and the current barely move, and the current is
large enough to measure R by, adds to a least-squares fit of ``u = R i``. The law takes
a new R only when a step begins, so no hold or transient sees its model change.

Where the current is not measured, the dead-zone adaptation's edges tell it
(:class:`EdgeResistanceTracker`): each edge is a preload torque in motor volts, ∝ R.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ResistanceTracking:
    """Settings of :class:`ResistanceTracker`."""

    window: int = 40
    #: still: the two halves of a window differ by less than this in mean angle and current
    still_deg: float = 0.01
    still_current_a: float = 0.003
    min_current_a: float = 0.15
    #: the least-squares fit's memory in accepted windows (forgetting 1 − 1/memory)
    memory_windows: float = 60.0
    #: the commissioned R counts as this many windows at ``min_current_a`` before any data
    prior_windows: float = 2.0
    #: the law takes a new ratio (at its next step) when it moved this much [fraction]
    #: (copper: 3 % is about 8 K; a smaller change is within what the fit can tell),
    #: and not before this many windows were fitted
    apply_step: float = 0.03
    min_windows: int = 8
    #: the estimate stays within these factors of the commissioned R (−40…120 °C and more)
    bounds: tuple[float, float] = (0.6, 1.8)


class ResistanceTracker:
    """The armature resistance's ratio to the commissioned value, from still windows.

    Each accepted window contributes its mean voltage ``ū`` and current ``ī`` to a
    least-squares fit of ``ū = R ī`` through the origin with exponential forgetting:
    ``R = Σ λᵏ ū ī / Σ λᵏ ī²``. Windows at a large current weigh most (their ratio is
    the least disturbed by the current's noise and offset), and the forgetting follows a
    slow thermal drift. The commissioned R enters as a weak prior that the data outweighs
    after a few windows.
    """

    def __init__(self, commissioned_ohm: float, cfg: ResistanceTracking | None = None) -> None:
        if not commissioned_ohm > 0:
            raise ValueError(f"commissioned_ohm={commissioned_ohm} must be positive")
        self.cfg = cfg or ResistanceTracking()
        self.commissioned_ohm = float(commissioned_ohm)
        n = self.cfg.window
        self._angle = np.zeros(n)
        self._current = np.zeros(n)
        self._voltage = np.zeros(n)
        self._k = 0
        self._forget = 1.0 - 1.0 / self.cfg.memory_windows
        prior = self.cfg.prior_windows * self.cfg.min_current_a**2
        self._sum_ii = prior
        self._sum_ui = prior * self.commissioned_ohm
        #: windows accepted so far
        self.windows = 0
        #: the ratio the law runs with (changed only by :meth:`take`)
        self.applied = 1.0

    @property
    def ratio(self) -> float:
        """The fitted resistance over the commissioned one, within the bounds."""
        lo, hi = self.cfg.bounds
        return min(max(self._sum_ui / self._sum_ii / self.commissioned_ohm, lo), hi)

    def reset(self) -> None:
        self._k = 0

    def update(self, angle_deg: float, current_a: float, voltage_v: float) -> bool:
        """Take one sample (the voltage applied up to it); True when a window was fitted."""
        n = self.cfg.window
        j = self._k % n
        self._angle[j], self._current[j], self._voltage[j] = angle_deg, current_a, voltage_v
        self._k += 1
        if self._k % n or self._k < n or not self._still():
            return False
        mean_i = float(np.mean(self._current))
        if abs(mean_i) < self.cfg.min_current_a:
            return False
        mean_u = float(np.mean(self._voltage))
        self._sum_ii = self._forget * self._sum_ii + mean_i * mean_i
        self._sum_ui = self._forget * self._sum_ui + mean_u * mean_i
        self.windows += 1
        return True

    def _still(self) -> bool:
        """The window (complete and in time order) shows a plate and armature at rest."""
        c, half = self.cfg, self.cfg.window // 2
        drift_deg = abs(float(np.mean(self._angle[half:]) - np.mean(self._angle[:half])))
        drift_a = abs(float(np.mean(self._current[half:]) - np.mean(self._current[:half])))
        return drift_deg <= c.still_deg and drift_a <= c.still_current_a

    def take(self) -> float | None:
        """The ratio for the law's next step when it moved by ``apply_step`` since the
        last one taken (then it becomes :attr:`applied`), else None."""
        ratio = self.ratio
        if self.windows < self.cfg.min_windows:
            return None
        if abs(ratio / self.applied - 1.0) < self.cfg.apply_step:
            return None
        self.applied = ratio
        return ratio


@dataclass(frozen=True)
class EdgeResistanceTracking:
    """Settings of :class:`EdgeResistanceTracker`."""

    #: the two sides' ratios must agree within this fraction: an edge the adaptation has
    #: not yet moved (its side not visited since the set was loaded) still reads 1, and
    #: its neighbour's ratio is then no measurement of R
    agreement: float = 0.12
    #: the law takes a new ratio (at its next step) when it moved this much [fraction]:
    #: the edges' spread about the truth after adaptation is about 2 % (static-gain bias,
    #: rest-to-rest scatter), so a smaller change is not a temperature change
    apply_step: float = 0.03
    #: the same bounds as the current's fit (−40…120 °C and more)
    bounds: tuple[float, float] = ResistanceTracking().bounds


class EdgeResistanceTracker:
    """The armature resistance's ratio to the commissioned value, from adapted edges.

    Where the current is not measured, the dead-zone adaptation still sees what
    temperature changes: each edge is a spring's preload torque in motor volts,
    ``b = T R / Km``, so with the preload and the motor constant fixed, each adapted
    edge over the set's edge (adapted at commissioning, at the set's R) is a measurement
    of ``R / R_set``. The two sides' ratios combine as their geometric mean (the mean of
    their logarithms: a ratio and its inverse weigh alike) when they agree.
    """

    def __init__(
        self, edges_v: tuple[float, float], cfg: EdgeResistanceTracking | None = None
    ) -> None:
        b_u, b_l = edges_v
        if not (b_u > 0 and b_l < 0):
            raise ValueError(f"edges_v={edges_v}: need b_u > 0 and b_l < 0 to scale with R")
        self.cfg = cfg or EdgeResistanceTracking()
        self.edges_v = (float(b_u), float(b_l))
        #: the ratio the law runs with (changed only by :meth:`take`)
        self.applied = 1.0

    def ratio(self, b_u_v: float, b_l_v: float) -> float | None:
        """The resistance ratio the edges measure, within the bounds; None when the
        sides disagree (or an edge has lost its sign)."""
        up, low = b_u_v / self.edges_v[0], b_l_v / self.edges_v[1]
        if not (up > 0 and low > 0) or abs(np.log(up / low)) > np.log1p(self.cfg.agreement):
            return None
        lo, hi = self.cfg.bounds
        return min(max(float(np.sqrt(up * low)), lo), hi)

    def take(self, b_u_v: float, b_l_v: float) -> float | None:
        """The ratio for the law's next step when it moved by ``apply_step`` since the
        last one taken (then it becomes :attr:`applied`), else None."""
        ratio = self.ratio(b_u_v, b_l_v)
        if ratio is None or abs(ratio / self.applied - 1.0) < self.cfg.apply_step:
            return None
        self.applied = ratio
        return ratio
