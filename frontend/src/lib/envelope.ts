/**
 * The closed-loop step specification (SPEC §2, thesis §2.2 and Fig. 2) as an envelope a
 * step response must stay inside, in degrees against seconds since the command.
 *
 * For a step from r0 to r1 (Δ = r1 − r0, |Δ| in %angle, 1 %angle = 0.9°):
 * - the response may not pass r1 + 5 % of Δ (overshoot);
 * - 10 % of the step within 20 ms (delay), and 90 % within 20 ms + T_step, with T_step
 *   20 / 40 / 60 ms for |Δ| < 3, 3…10, > 10 %angle (a bound that follows from the delay
 *   and step-time items together);
 * - from 200 ms on (settling) within ± max(2 % of |Δ|, 0.10 %angle) of r1.
 */

export const DEG_PER_PERCENT = 0.9;
export const DELAY_S = 0.02;
export const SETTLING_S = 0.2;
export const OVERSHOOT_FRACTION = 0.05;
export const WINDOW_S = 0.4;

export function stepTimeLimitS(deltaDeg: number): number {
  const pct = Math.abs(deltaDeg) / DEG_PER_PERCENT;
  if (pct < 3) return 0.02;
  if (pct <= 10) return 0.04;
  return 0.06;
}

export function settlingBandDeg(deltaDeg: number): number {
  return Math.max(0.02 * Math.abs(deltaDeg), 0.1 * DEG_PER_PERCENT);
}

export interface Envelope {
  fromDeg: number;
  toDeg: number;
  /** Corner times [s] of the piecewise-constant bounds (ascending, first is 0). */
  t_s: number[];
  /** Bounds on each interval [t_s[i], t_s[i+1]) (last one until the window's end). */
  lower: number[];
  upper: number[];
  windowS: number;
}

export function specEnvelope(fromDeg: number, toDeg: number, windowS = WINDOW_S): Envelope {
  if (!Number.isFinite(fromDeg) || !Number.isFinite(toDeg)) {
    throw new RangeError(`step angles must be finite, got ${fromDeg} → ${toDeg}`);
  }
  const delta = toDeg - fromDeg;
  if (delta === 0) throw new RangeError(`a step needs two different angles, got ${fromDeg}`);
  const sign = Math.sign(delta);
  const mag = Math.abs(delta);
  const band = settlingBandDeg(delta);
  const over = OVERSHOOT_FRACTION * mag;
  const t90 = DELAY_S + stepTimeLimitS(delta);
  // Work in "progress" units p = (θ − r0)·sign, then map back.
  const corners = [0, DELAY_S, t90, SETTLING_S];
  const lowP = [-Infinity, 0.1 * mag, 0.9 * mag, mag - band];
  const highP = [mag + over, mag + over, mag + over, mag + Math.min(over, band)];
  const toDegAt = (p: number) => fromDeg + sign * p;
  const lower = sign > 0 ? lowP.map(toDegAt) : highP.map(toDegAt);
  const upper = sign > 0 ? highP.map(toDegAt) : lowP.map(toDegAt);
  return { fromDeg, toDeg, t_s: corners, lower, upper, windowS };
}

/** The bound interval index for time t (−1 before the command). */
function interval(env: Envelope, t: number): number {
  if (t < 0) return -1;
  let i = 0;
  while (i + 1 < env.t_s.length && t >= env.t_s[i + 1]) i++;
  return i;
}

export interface Violation {
  t_s: number;
  angleDeg: number;
  bound: "lower" | "upper";
}

/** Samples of a response (t since the command [s], angle [deg]) that leave the envelope. */
export function violations(env: Envelope, t_s: ArrayLike<number>, angleDeg: ArrayLike<number>) {
  if (t_s.length !== angleDeg.length) {
    throw new RangeError(`t_s and angleDeg differ in length (${t_s.length} vs ${angleDeg.length})`);
  }
  const out: Violation[] = [];
  for (let k = 0; k < t_s.length; k++) {
    const i = interval(env, t_s[k]);
    if (i < 0 || t_s[k] > env.windowS) continue;
    const y = angleDeg[k];
    if (y < env.lower[i]) out.push({ t_s: t_s[k], angleDeg: y, bound: "lower" });
    else if (y > env.upper[i]) out.push({ t_s: t_s[k], angleDeg: y, bound: "upper" });
  }
  return out;
}

/** Staircase polylines of the bounds for plotting: x, lower and upper at each x. */
export function envelopePolylines(env: Envelope, nPoints = 401) {
  const xs: number[] = [];
  const lo: (number | null)[] = [];
  const hi: (number | null)[] = [];
  for (let k = 0; k < nPoints; k++) {
    const t = (env.windowS * k) / (nPoints - 1);
    const i = interval(env, t);
    xs.push(t);
    lo.push(Number.isFinite(env.lower[i]) ? env.lower[i] : null);
    hi.push(Number.isFinite(env.upper[i]) ? env.upper[i] : null);
  }
  return { xs, lo, hi };
}
