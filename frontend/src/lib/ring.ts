/**
 * A fixed-capacity ring of rows (x plus N series) for the live plot, with gap rows.
 *
 * A gap row has every series value NaN; the plot draws it as a break in the lines
 * (uPlot breaks lines at null, and {@link ColumnRing.window} turns NaN into null).
 */
export class ColumnRing {
  readonly capacity: number;
  readonly nSeries: number;
  private xs: Float64Array;
  private cols: Float64Array[];
  private start = 0;
  private count = 0;

  constructor(capacity: number, nSeries: number) {
    if (!Number.isInteger(capacity) || capacity < 2) {
      throw new RangeError(`capacity must be an integer >= 2, got ${capacity}`);
    }
    if (!Number.isInteger(nSeries) || nSeries < 1) {
      throw new RangeError(`nSeries must be an integer >= 1, got ${nSeries}`);
    }
    this.capacity = capacity;
    this.nSeries = nSeries;
    this.xs = new Float64Array(capacity);
    this.cols = Array.from({ length: nSeries }, () => new Float64Array(capacity));
  }

  get length(): number {
    return this.count;
  }

  /** The newest x, or NaN when empty. */
  get lastX(): number {
    return this.count === 0 ? NaN : this.xs[(this.start + this.count - 1) % this.capacity];
  }

  /** Append one row; the oldest row is dropped when full. Missing values are NaN. */
  push(x: number, values: ReadonlyArray<number | null | undefined>): void {
    const i = (this.start + this.count) % this.capacity;
    this.xs[i] = x;
    for (let s = 0; s < this.nSeries; s++) {
      const v = values[s];
      this.cols[s][i] = v === null || v === undefined ? NaN : v;
    }
    if (this.count < this.capacity) this.count++;
    else this.start = (this.start + 1) % this.capacity;
  }

  /** Append a gap row at x (every series NaN), unless the newest row already is one. */
  pushGap(x: number): void {
    if (this.count > 0 && this.isGapAt(this.count - 1)) return;
    this.push(x, []);
  }

  clear(): void {
    this.start = 0;
    this.count = 0;
  }

  private isGapAt(k: number): boolean {
    const i = (this.start + k) % this.capacity;
    return this.cols.every((c) => Number.isNaN(c[i]));
  }

  /**
   * The rows with x in (lastX - span, lastX], oldest first, as uPlot data:
   * [xs, series0, series1, ...] with NaN as null.
   */
  window(span: number): [number[], ...(number | null)[][]] {
    const last = this.lastX;
    const xs: number[] = [];
    const ys: (number | null)[][] = Array.from({ length: this.nSeries }, () => []);
    for (let k = 0; k < this.count; k++) {
      const i = (this.start + k) % this.capacity;
      if (!(this.xs[i] > last - span)) continue;
      xs.push(this.xs[i]);
      for (let s = 0; s < this.nSeries; s++) {
        const v = this.cols[s][i];
        ys[s].push(Number.isNaN(v) ? null : v);
      }
    }
    return [xs, ...ys];
  }
}
