/**
 * Helpers for the result plots: x–y curves (Nyquist, sweep) for uPlot's mode 2, and
 * merging scattered points (FRA) onto a curve's x grid for uPlot's shared-x mode 1.
 */

export type Num = number | null;

/**
 * Merge a curve (x sorted ascending) and points at other x into one sorted x array with a
 * column per input; a column holds null where its input has no value at that x.
 */
export function mergeOnX(curve: { x: Num[]; ys: Num[][] }, points: { x: Num[]; ys: Num[][] }) {
  const rows: { x: number; c: Num[]; p: Num[] }[] = [];
  const nc = curve.ys.length;
  const np = points.ys.length;
  curve.x.forEach((x, i) => {
    if (x != null) rows.push({ x, c: curve.ys.map((y) => y[i] ?? null), p: new Array(np).fill(null) });
  });
  points.x.forEach((x, i) => {
    if (x != null) rows.push({ x, c: new Array(nc).fill(null), p: points.ys.map((y) => y[i] ?? null) });
  });
  rows.sort((a, b) => a.x - b.x);
  return [
    rows.map((r) => r.x),
    ...Array.from({ length: nc }, (_, k) => rows.map((r) => r.c[k])),
    ...Array.from({ length: np }, (_, k) => rows.map((r) => r.p[k])),
  ] as Num[][];
}

/** Pairs whose coordinates are both finite (null or non-finite values break the curve). */
export function finitePairs(xs: Num[], ys: Num[]): { x: number[]; y: number[] } {
  const x: number[] = [];
  const y: number[] = [];
  for (let i = 0; i < Math.min(xs.length, ys.length); i++) {
    const a = xs[i];
    const b = ys[i];
    if (a != null && b != null && Number.isFinite(a) && Number.isFinite(b)) {
      x.push(a);
      y.push(b);
    }
  }
  return { x, y };
}

/**
 * A square-ish window around the critical point −1 for a Nyquist plot: the part of the
 * curve within `reach` of the origin decides it, so an integrator's huge low-frequency
 * values do not squash the region that matters.
 */
export function nyquistWindow(re: number[], im: number[], reach = 4): { x: [number, number]; y: [number, number] } {
  let x0 = -1.5, x1 = 0.5, y0 = -1.5, y1 = 1.5;
  for (let i = 0; i < re.length; i++) {
    if (Math.hypot(re[i], im[i]) > reach) continue;
    x0 = Math.min(x0, re[i]); x1 = Math.max(x1, re[i]);
    y0 = Math.min(y0, im[i]); y1 = Math.max(y1, im[i]);
  }
  return squareWindow([x0, x1], [y0, y1]);
}

/** Equal extents in x and y (the smaller one grown about its centre), 5 % margin. */
export function squareWindow(x: [number, number], y: [number, number]): { x: [number, number]; y: [number, number] } {
  const half = 0.525 * Math.max(x[1] - x[0], y[1] - y[0]);
  const cx = (x[0] + x[1]) / 2;
  const cy = (y[0] + y[1]) / 2;
  return { x: [cx - half, cx + half], y: [cy - half, cy + half] };
}

/** The value of a curve (x ascending) nearest to x on a log axis, with its index. */
export function nearestLog(xs: number[], x: number): number {
  let best = -1;
  let dist = Infinity;
  for (let i = 0; i < xs.length; i++) {
    const d = Math.abs(Math.log(xs[i] / x));
    if (d < dist) { dist = d; best = i; }
  }
  return best;
}
