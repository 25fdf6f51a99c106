// @vitest-environment jsdom
import { cleanup, render, screen } from "@testing-library/react";
import { afterEach, describe, expect, it } from "vitest";
import { GLOSSARY } from "../lib/glossary";
import { BatteryGroups, groupRows } from "./BatteryGroups";

afterEach(cleanup);

const steps = [
  { group: "through", pass: true },
  { group: "above", pass: true },
  { group: "above", pass: false },
  { group: "below", pass: true },
];

describe("the battery's groups", () => {
  it("count each group's passed steps, in SPEC §3's order, with the server's verdict", () => {
    expect(groupRows({ above: false, below: true, through: true }, steps)).toEqual([
      { group: "above", passed: 1, total: 2, pass: false },
      { group: "below", passed: 1, total: 1, pass: true },
      { group: "through", passed: 1, total: 1, pass: true },
    ]);
    // without the server's verdict a group passes when all its steps do
    expect(groupRows(undefined, steps).map((r) => r.pass)).toEqual([false, true, true]);
    // a verdict without steps (an old run) keeps its verdict, no count
    expect(groupRows({ below: true }, [])).toEqual([{ group: "below", passed: null, total: null, pass: true }]);
  });

  it("render as a table with pass/fail badges and defined headers, never raw JSON", () => {
    render(<BatteryGroups groupsPassed={{ above: false, below: true, through: true }} steps={steps} />);
    const table = screen.getByTestId("battery-groups");
    expect(table.textContent).not.toMatch(/[{}"]/);
    const above = screen.getByTestId("group-above");
    expect(above.textContent).toBe("above1/2FAIL");
    expect(above.className).toBe("fail");
    expect(above.querySelector(".badge.fail")).not.toBeNull();
    expect(screen.getByTestId("group-below").querySelector(".badge.pass")?.textContent).toBe("pass");
    for (const th of table.querySelectorAll("th")) {
      const name = th.querySelector(".defined")!.getAttribute("data-term")!;
      expect(th.querySelector(".defined")!.getAttribute("title")).toContain(GLOSSARY[name].definition);
    }
  });

  it("show nothing for a run without groups", () => {
    const { container } = render(<BatteryGroups groupsPassed={{}} steps={[]} />);
    expect(container.innerHTML).toBe("");
  });
});
