/**
 * Frequency response of a discrete state-space model (SISO): H(e^{jωh}) = C (zI − A)⁻¹ B + D,
 * by complex Gaussian elimination with partial pivoting (the models here are 3rd–10th order).
 */
type C = [number, number];

const mul = (a: C, b: C): C => [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]];
const sub = (a: C, b: C): C => [a[0] - b[0], a[1] - b[1]];
const div = (a: C, b: C): C => {
  const d = b[0] * b[0] + b[1] * b[1];
  return [(a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d];
};
const abs = (a: C) => Math.hypot(a[0], a[1]);

export interface StateSpace {
  A: number[][];
  B: number[][];
  C: number[][];
  D: number[][];
  period_s: number;
}

/** H at one angular frequency ω [rad/s] (as [re, im]). */
export function freqResponse(m: StateSpace, omega: number): C {
  const n = m.A.length;
  if (!n || m.B.length !== n || m.C[0]?.length !== n) {
    throw new RangeError(`state-space shapes do not match: A ${n}×${n}, B ${m.B.length}×1, C 1×${m.C[0]?.length}`);
  }
  const z: C = [Math.cos(omega * m.period_s), Math.sin(omega * m.period_s)];
  // M = zI − A, solve M x = B
  const M: C[][] = m.A.map((row, i) => row.map((a, j) => sub(i === j ? z : [0, 0], [a, 0])));
  const x: C[] = m.B.map((r) => [r[0], 0]);
  for (let k = 0; k < n; k++) {
    let p = k;
    for (let i = k + 1; i < n; i++) if (abs(M[i][k]) > abs(M[p][k])) p = i;
    [M[k], M[p]] = [M[p], M[k]];
    [x[k], x[p]] = [x[p], x[k]];
    for (let i = k + 1; i < n; i++) {
      const f = div(M[i][k], M[k][k]);
      for (let j = k; j < n; j++) M[i][j] = sub(M[i][j], mul(f, M[k][j]));
      x[i] = sub(x[i], mul(f, x[k]));
    }
  }
  for (let k = n - 1; k >= 0; k--) {
    let s = x[k];
    for (let j = k + 1; j < n; j++) s = sub(s, mul(M[k][j], x[j]));
    x[k] = div(s, M[k][k]);
  }
  let h: C = [m.D[0]?.[0] ?? 0, 0];
  for (let j = 0; j < n; j++) h = [h[0] + m.C[0][j] * x[j][0], h[1] + m.C[0][j] * x[j][1]];
  return h;
}

/** Magnitude [dB] and unwrapped phase [deg] on a log grid of ω [rad/s]. */
export function bode(m: StateSpace, omegaMin = 1, omegaMax = 1000, points = 200) {
  const w: number[] = [];
  const magDb: number[] = [];
  const phaseDeg: number[] = [];
  let prev: number | null = null;
  for (let k = 0; k < points; k++) {
    const omega = omegaMin * (omegaMax / omegaMin) ** (k / (points - 1));
    const h = freqResponse(m, omega);
    let ph = (Math.atan2(h[1], h[0]) * 180) / Math.PI;
    if (prev !== null) while (ph - prev > 180) ph -= 360;
    if (prev !== null) while (ph - prev < -180) ph += 360;
    prev = ph;
    w.push(omega);
    magDb.push(20 * Math.log10(abs(h)));
    phaseDeg.push(ph);
  }
  return { w, magDb, phaseDeg };
}
