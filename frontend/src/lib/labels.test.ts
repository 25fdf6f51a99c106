import { describe, expect, it } from "vitest";
import { humanize, labelOf, pathLabel } from "./labels";

describe("labels for people", () => {
  it("names known keys and reads a key's unit from its suffix", () => {
    expect(labelOf("fr_max_db_vs_fra")).toBe("largest gain error vs FRA [dB]");
    expect(labelOf("limit_cycle")).toBe("limit-cycle analysis");
    expect(labelOf("settling_ms")).toBe("settling time [ms]"); // the glossary's label
    expect(labelOf("inertia_kgm2")).toBe("inertia [kg·m²]");
    expect(labelOf("torque_constant_nm_per_a")).toBe("torque constant [N·m/A]");
    expect(labelOf("cooling_fan_rpm_ms")).toBe("cooling fan rpm [ms]"); // unknown: its suffix
    expect(labelOf("initial_b_u_v")).toBe("initial b_u, opening edge [V]");
    expect(labelOf("upper")).toBe("above (opening edge b_u)"); // one vocabulary for the sides
    expect(labelOf("groups_passed")).toBe("groups passed");
  });

  it("turns a content path into words, keeping indices", () => {
    expect(pathLabel("dead_zone.b_l_v")).toBe("dead zone › b_l, closing edge [V]");
    expect(pathLabel("battery.steps[10].overshoot_pct")).toBe("step battery › steps[10] › overshoot [%]");
  });

  it("writes server text's identifiers in words", () => {
    expect(humanize("dead_zone: guard_band_deg, overlap_band_deg not measured (data sheet)")).toBe(
      "dead zone: guard band [°], overlap band half-width [°] not measured (data sheet)",
    );
    expect(humanize("battery passed 0/16")).toBe("battery passed 0/16");
  });
});
