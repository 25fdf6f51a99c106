import { describe, expect, it } from "vitest";
import { finitePairs, mergeOnX, nearestLog, nyquistWindow, squareWindow } from "./xy";

describe("mergeOnX", () => {
  it("puts the points on the curve's grid, in order, with nulls elsewhere", () => {
    const m = mergeOnX({ x: [1, 10, 100], ys: [[0, -3, -20]] }, { x: [5, 50], ys: [[-1, null], [null, -10]] });
    expect(m[0]).toEqual([1, 5, 10, 50, 100]);
    expect(m[1]).toEqual([0, null, -3, null, -20]);
    expect(m[2]).toEqual([null, -1, null, null, null]);
    expect(m[3]).toEqual([null, null, null, -10, null]);
  });
});

describe("finitePairs", () => {
  it("drops pairs with a null or non-finite coordinate", () => {
    expect(finitePairs([1, null, 3, 4], [1, 2, Infinity, 4])).toEqual({ x: [1, 4], y: [1, 4] });
  });
});

describe("nyquistWindow", () => {
  it("always shows −1 and ignores far-away low-frequency values", () => {
    // an integrator loop: L = k/(jω) has re 0, im −k/ω; huge at low ω
    const w = [0.01, 0.1, 1, 10, 100];
    const re = w.map(() => -0.2);
    const im = w.map((x) => -10 / x);
    const win = nyquistWindow(re, im);
    expect(win.x[0]).toBeLessThan(-1);
    expect(win.x[1]).toBeGreaterThan(0);
    expect(win.y[0]).toBeGreaterThan(-5); // -1000 is not in the window
    expect(win.y[0]).toBeLessThan(-1);
  });
});

describe("nearestLog", () => {
  it("finds the nearest grid point in log distance", () => {
    expect(nearestLog([1, 10, 100], 4)).toBe(1); // log10(4)=0.6 is nearer 1 than 0
    expect(nearestLog([1, 10, 100], 2)).toBe(0);
  });
});

describe("squareWindow", () => {
  it("gives x and y the same extent, so circles stay round", () => {
    const w = squareWindow([-4, 1], [-1, 1]);
    expect(w.x[1] - w.x[0]).toBeCloseTo(w.y[1] - w.y[0]);
    expect(w.x[0]).toBeLessThan(-4);
    expect(w.y[0]).toBeCloseTo(-2.625);
  });
});
