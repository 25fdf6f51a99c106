"""A quasi-static throttle with a dead-zone and Coulomb friction, for analysis tests.

The spring's equivalent voltage is ``s(θ) = b_u + (θ − θ0)/K_u`` above limp-home and
``b_l + (θ − θ0)/K_l`` below; at limp-home it takes any value in [b_l, b_u]. The plate
sticks while ``|u − s(θ)|`` stays within the break-away voltage f_s, and once it slides
it stays in kinetic balance ``u = s(θ) ± f_k`` until the command reverses.
"""

import numpy as np


class QuasiStaticPlate:
    def __init__(self, theta0=17.5, b_u=1.05, b_l=-1.2, k_u=95.0, k_l=14.0, f_s=0.05, f_k=0.03):
        self.theta0, self.b_u, self.b_l, self.k_u, self.k_l = theta0, b_u, b_l, k_u, k_l
        self.f_s, self.f_k = f_s, f_k

    def angle_at(self, s):
        """Angle whose spring voltage is s (limp-home inside the dead-zone)."""
        if s > self.b_u:
            return self.theta0 + self.k_u * (s - self.b_u)
        if s < self.b_l:
            return self.theta0 + self.k_l * (s - self.b_l)
        return self.theta0

    def spring_range(self, theta):
        """(lowest, highest) spring voltage at theta."""
        if theta > self.theta0:
            s = self.b_u + (theta - self.theta0) / self.k_u
            return s, s
        if theta < self.theta0:
            s = self.b_l + (theta - self.theta0) / self.k_l
            return s, s
        return self.b_l, self.b_u

    def run(self, u, noise_deg=0.0, seed=0):
        rng = np.random.default_rng(seed)
        theta = self.angle_at(u[0])
        sliding = 0
        out = np.empty(len(u))
        prev = u[0]
        for i, v in enumerate(u):
            d = np.sign(v - prev)
            prev = v
            if d != 0 and d != sliding:
                sliding = 0  # a reversal: stuck until break-away
            lo, hi = self.spring_range(theta)
            limit = self.f_k if sliding else self.f_s
            if v - hi > limit:
                theta = self.angle_at(v - self.f_k)
                sliding = 1
            elif lo - v > limit:
                theta = self.angle_at(v + self.f_k)
                sliding = -1
            out[i] = theta
        return out + noise_deg * rng.standard_normal(len(u))
