/// <reference types="node" />
import { readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { describe, expect, it } from "vitest";
import { BATTERY_METRICS, EVIDENCE_VALUES, GLOSSARY, HEALTH_VALUES, definitionOf, labelWithUnit, term } from "./glossary";
import { LIVE_SERIES } from "./telemetry";

const root = join(dirname(fileURLToPath(import.meta.url)), "../../..");
const source = (path: string) => readFileSync(join(root, path), "utf8");

/** The field names of the runtime's telemetry record (app/runtime/layout.py RECORD_DTYPE). */
function telemetryFields(): string[] {
  const block = /RECORD_DTYPE = np\.dtype\(\s*\[([\s\S]*?)\]\s*\)/.exec(source("app/runtime/layout.py"))?.[1] ?? "";
  return [...block.matchAll(/\("(\w+)",\s*"[<>|]?\w+"\)/g)].map((m) => m[1]);
}

/** The specification items the battery scores (core/metrics.py ITEMS). */
function specItems(): string[] {
  const tuple = /^ITEMS = \(([^)]*)\)/m.exec(source("core/metrics.py"))?.[1] ?? "";
  return [...tuple.matchAll(/"(\w+)"/g)].map((m) => m[1]);
}

// the unit a name's suffix implies (SPEC §1: names carry their unit)
const SUFFIX_UNITS: [RegExp, string[]][] = [
  [/_deg_per_v$/, ["°/V"]],
  [/_rad_s$/, ["rad/s"]],
  [/_nm_per_a$/, ["N·m/A"]],
  [/_per_k$/, ["1/K"]],
  [/_deg$/, ["°"]],
  [/_v$/, ["V"]],
  [/_a$/, ["A"]],
  [/_ms$/, ["ms"]],
  [/_s$/, ["s"]],
  [/_pct$/, ["%", "%angle"]],
  [/_percent$/, ["%"]],
  [/_db(_vs_fra)?$/, ["dB"]],
  [/_c$/, ["°C"]],
];

describe("the glossary", () => {
  it("defines every field of the telemetry record", () => {
    const fields = telemetryFields();
    expect(fields.length).toBeGreaterThanOrEqual(17); // the parse found the record
    expect(fields).toContain("sensor1_deg");
    for (const f of fields) expect(GLOSSARY[f], f).toBeDefined();
  });

  it("defines every battery metric, and the battery table shows exactly the spec's items", () => {
    const items = specItems();
    expect(items).toHaveLength(5);
    expect([...BATTERY_METRICS]).toEqual(items);
    for (const f of items) expect(GLOSSARY[f], f).toBeDefined();
    expect(term("ss_error_pct").unit).toBe("%angle");
  });

  it("defines the live readouts, the loop health and the review's evidence", () => {
    for (const f of [...LIVE_SERIES, ...HEALTH_VALUES, ...EVIDENCE_VALUES]) expect(GLOSSARY[f], f).toBeDefined();
  });

  it("gives each entry a label, a definition and the unit its name carries", () => {
    for (const [name, t] of Object.entries(GLOSSARY)) {
      expect(t.label.length, name).toBeGreaterThan(0);
      expect(t.definition.length, name).toBeGreaterThan(20);
      const implied = SUFFIX_UNITS.find(([re]) => re.test(name));
      if (implied) expect(implied[1], name).toContain(t.unit);
    }
  });

  it("writes labels and tooltips for people, and refuses an unknown name", () => {
    expect(labelWithUnit("sensor1_deg")).toBe("sensor 1 (primary) [°]");
    expect(labelWithUnit("overruns")).toBe("overruns");
    expect(definitionOf("delay_ms")).toMatch(/^delay \[ms\]: .*10 % of the step.*≤ 20 ms/);
    expect(() => term("warp_factor")).toThrow(/no entry for warp_factor/);
  });
});

describe("plot legends", () => {
  it("define every legend entry the dashboard draws", async () => {
    const { legendDefinition } = await import("./glossary");
    const legends = [
      "time [s]", "Time", "reference [°]", "sensor 1 (primary) [°]", "sensor 2 (redundant) [°]", "commanded voltage [V]",
      "b_l [V]", "b_u [V]", "dead-zone position [°]", "position [°]", "true b_l (simulator)", "t [s]",
      "rising voltage", "falling voltage", "b_u 1.050 V", "limp-home 17.50°", "model", "FRA", "measured", "model (simulated)",
      "+99 %", "−99 %", "ACF", "CCF", "ω [rad/s]", "|G| [dB]", "∠G [°]", "|L| now", "|S|", "|T|", "∠L", "L previous",
      "L(e^{jωh})", "G(e^{jωh})", "ω < 0", "unit circle about −1", "−1", "−1/N(A)", "stable limit cycle", "unstable limit cycle",
      "lower", "upper", "angle [°]",
    ];
    for (const l of legends) expect(legendDefinition(l), l).toMatch(/\]?: .{20,}/);
    expect(legendDefinition("sensor 1 (primary) [°]")).toBe(definitionOf("sensor1_deg"));
    expect(legendDefinition("|S| previous")).toMatch(/^\|S\|, sensitivity/);
    expect(legendDefinition("warp core")).toBeNull();
  });
});

describe("diff rows of the review", () => {
  it("define every path of a complete parameter set", async () => {
    const { pathDefinition } = await import("./glossary");
    const content = JSON.parse(source("frontend/e2e/baseline-content.json"));
    const paths: string[] = [];
    const walk = (v: unknown, path: string) => {
      if (v && typeof v === "object" && !Array.isArray(v)) for (const [k, x] of Object.entries(v)) walk(x, path ? `${path}.${k}` : k);
      else if (Array.isArray(v) && v.length && typeof v[0] === "object" && !Array.isArray(v[0])) v.forEach((x, i) => walk(x, `${path}[${i}]`));
      else paths.push(path);
    };
    walk(content, "");
    expect(paths.length).toBeGreaterThan(50);
    for (const p of paths) expect(pathDefinition(p), p).toMatch(new RegExp(`^${p.replace(/[[\].]/g, "\\$&")}: .{20,}`));
    // the leaf's own entry wins over its section's
    expect(pathDefinition("controller.above.weights.Q2")).toContain(GLOSSARY.Q2.definition);
    expect(pathDefinition("evidence.battery.steps[3].to_deg")).toContain(GLOSSARY.to_deg.definition);
    expect(pathDefinition("nowhere.warp")).toBeNull();
  });
});
