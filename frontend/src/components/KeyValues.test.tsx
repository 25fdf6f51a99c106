// @vitest-environment jsdom
import { cleanup, render, screen } from "@testing-library/react";
import { afterEach, describe, expect, it } from "vitest";
import { GLOSSARY } from "../lib/glossary";
import { KeyValues, metricText } from "./Jobs";

afterEach(cleanup);

describe("the job metrics table", () => {
  it("labels each metric with its unit and its definition as a tooltip", () => {
    render(<KeyValues testId="kv" data={{ duration_ms: 1135, scale_deg_per_v: 4.91968123, wall_time_s: 1.0044 }} />);
    const names = [...screen.getByTestId("kv").querySelectorAll("th .defined")];
    expect(names.map((n) => n.textContent)).toEqual(["duration [ms]", "primary sensor gain [°/V]", "run time [s]"]);
    expect(names[0].getAttribute("title")).toContain(GLOSSARY.duration_ms.definition);
    expect(screen.getByTestId("kv").textContent).toContain("4.9197");
  });

  it("draws nested objects and lists of objects as tables, not JSON", () => {
    const data = {
      results: [{ side: "lower", K_deg_per_v: 20.57, b_v: -1.45 }, { side: "upper", K_deg_per_v: 123.9, b_v: 1.09 }],
      simulator_truth: { b_u_v: 1.05 },
      sides: ["lower", "upper"],
    };
    render(<KeyValues testId="kv" data={data} />);
    const text = screen.getByTestId("kv").textContent ?? "";
    expect(text).not.toMatch(/[{}"]/);
    expect(text).toContain("below (closing edge b_l), above (opening edge b_u)");
    expect(screen.getByTestId("kv").querySelectorAll("table.kv")).toHaveLength(3);
    expect(screen.getByTestId("kv").querySelectorAll("[data-undefined]")).toHaveLength(0);
  });

  it("marks a name the glossary lacks, in words", () => {
    render(<KeyValues testId="kv" data={{ warp_factor_ms: 3 }} />);
    const odd = screen.getByTestId("kv").querySelector("[data-undefined]")!;
    expect(odd.getAttribute("data-undefined")).toBe("warp_factor_ms");
    expect(odd.textContent).toBe("warp factor [ms]");
  });

  it("writes flags, identifiers and long lists for people", () => {
    expect(metricText(true)).toBe("yes");
    expect(metricText("max_duration_s")).toBe("max duration [s]");
    expect(metricText("closed-loop")).toBe("closed-loop");
    expect(metricText(Array.from({ length: 20 }, (_, i) => i))).toBe("20 values");
    expect(metricText(null)).toBe("—");
  });
});
