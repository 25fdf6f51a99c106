import { describe, expect, it } from "vitest";
import { bode, freqResponse } from "./bode";
import { parseNumericCsv } from "./csv";

describe("discrete frequency response", () => {
  it("matches b/(z − a) for a first-order model", () => {
    const a = 0.9, b = 0.1, h = 0.001;
    const m = { A: [[a]], B: [[b]], C: [[1]], D: [[0]], period_s: h };
    for (const w of [1, 50, 700]) {
      const z = { re: Math.cos(w * h), im: Math.sin(w * h) };
      const dre = z.re - a, dim = z.im;
      const d = dre * dre + dim * dim;
      const [re, im] = freqResponse(m, w);
      expect(re).toBeCloseTo((b * dre) / d, 12);
      expect(im).toBeCloseTo((-b * dim) / d, 12);
    }
    expect(bode(m, 0.01, 0.02, 2).magDb[0]).toBeCloseTo(0, 4); // DC gain b/(1 − a) = 1
  });

  it("gives −40 dB/decade and −180° far above two real poles", () => {
    // Two cascaded lags with poles 0.99 (ω ≈ 10 rad/s at h = 1 ms), gain 1 at DC.
    const p = 0.99;
    const m = { A: [[p, 0], [1 - p, p]], B: [[1 - p], [0]], C: [[0, 1]], D: [[0]], period_s: 0.001 };
    const { magDb, phaseDeg } = bode(m, 100, 1000, 2);
    expect(magDb[0] - magDb[1]).toBeGreaterThan(38);
    expect(magDb[0] - magDb[1]).toBeLessThan(42);
    expect(phaseDeg[0]).toBeLessThan(-160);
  });
});

describe("parseNumericCsv", () => {
  it("reads columns and NaN cells", () => {
    const c = parseNumericCsv("t_s,a\n0,1.5\n0.001,nan\n");
    expect(Array.from(c.t_s)).toEqual([0, 0.001]);
    expect(c.a[0]).toBe(1.5);
    expect(Number.isNaN(c.a[1])).toBe(true);
    expect(() => parseNumericCsv("a,b\n1\n")).toThrow(/row 2/);
  });
});
