/**
 * Min/max decimation for drawing: keep, in each of `buckets` equal x-intervals, the first
 * and last row and the rows holding each series' minimum and maximum, so peaks survive.
 * Rows where every series is null (gaps) are always kept, so breaks stay visible.
 */
export function minMaxDecimate(
  data: [number[], ...(number | null)[][]],
  buckets: number,
): [number[], ...(number | null)[][]] {
  const [xs, ...ys] = data;
  const n = xs.length;
  if (!Number.isInteger(buckets) || buckets < 1) {
    throw new RangeError(`buckets must be a positive integer, got ${buckets}`);
  }
  if (n <= buckets * 4) return data;
  const x0 = xs[0];
  const width = (xs[n - 1] - x0) / buckets || 1;
  const keep: number[] = [];
  let b0 = 0;
  while (b0 < n) {
    const bucket = Math.min(buckets - 1, Math.floor((xs[b0] - x0) / width));
    let b1 = b0;
    while (b1 + 1 < n && Math.min(buckets - 1, Math.floor((xs[b1 + 1] - x0) / width)) === bucket) {
      b1++;
    }
    const picked = new Set<number>([b0, b1]);
    for (const y of ys) {
      let iMin = -1;
      let iMax = -1;
      for (let i = b0; i <= b1; i++) {
        const v = y[i];
        if (v === null) continue;
        if (iMin < 0 || v < (y[iMin] as number)) iMin = i;
        if (iMax < 0 || v > (y[iMax] as number)) iMax = i;
      }
      if (iMin >= 0) picked.add(iMin);
      if (iMax >= 0) picked.add(iMax);
    }
    for (let i = b0; i <= b1; i++) {
      if (ys.every((y) => y[i] === null)) picked.add(i);
    }
    keep.push(...[...picked].sort((a, b) => a - b));
    b0 = b1 + 1;
  }
  return [keep.map((i) => xs[i]), ...ys.map((y) => keep.map((i) => y[i]))];
}
