// @vitest-environment jsdom
import { act, cleanup, fireEvent, render, screen } from "@testing-library/react";
import { afterEach, describe, expect, it, vi } from "vitest";
import type { UnitStatus } from "../api/client";
import { FaultBanner, whenText } from "./FaultBanner";

vi.mock("../auth", async () => {
  const served = (await import("../lib/fixtures/rules.json")).default;
  return { useAuth: () => ({ user: { id: 1, name: "olga", role: "operator" }, roles: served.roles }) };
});

afterEach(cleanup);

const latched: UnitStatus = {
  unit_id: 1,
  connected: true,
  alive: true,
  pid: 42,
  mode: "off",
  faults: ["OVERRUN", "WATCHDOG"],
  fault_message: "overrun: 4 consecutive deadlines missed",
  fault_at: new Date(Date.now() - 12_000).toISOString(),
  last_stall: "tick 1234: 7.2 ms late, preempted",
  last_stall_at: new Date(Date.now() - 12_500).toISOString(),
} as UnitStatus;

describe("the fault banner", () => {
  it("says what latched, when, the stall's cause and what to do", () => {
    render(<FaultBanner unitId={1} status={latched} onChange={() => {}} reset={vi.fn()} />);
    const banner = screen.getByTestId("fault-banner").textContent ?? "";
    expect(banner).toMatch(/Fault latched: overrun, watchdog/);
    expect(banner).not.toMatch(/OVERRUN|WATCHDOG/); // words, not the bit names
    expect(screen.getByTestId("fault-when").textContent).toBe(`at ${new Date(latched.fault_at!).toLocaleTimeString()}`);
    expect(banner).toContain("4 consecutive deadlines missed");
    expect(screen.getByTestId("fault-stall").textContent).toMatch(/cause.*7\.2 ms late, preempted/);
    expect(screen.getByTestId("fault-explained").querySelectorAll("li")).toHaveLength(3);
    expect(banner.match(/What to do:/g)).toHaveLength(2);
  });

  it("resets through the given call and hands the new status on; a refusal shows", async () => {
    const cleared = { ...latched, faults: [], fault_message: null, fault_at: null, last_stall: null } as UnitStatus;
    const reset = vi.fn().mockResolvedValueOnce(cleared).mockRejectedValueOnce(new Error("503: the worker does not answer"));
    const onChange = vi.fn();
    render(<FaultBanner unitId={3} status={latched} onChange={onChange} reset={reset} />);
    await act(async () => fireEvent.click(screen.getByRole("button", { name: "Reset fault" })));
    expect(reset).toHaveBeenCalledWith(3);
    expect(onChange).toHaveBeenCalledWith(cleared);
    await act(async () => fireEvent.click(screen.getByRole("button", { name: "Reset fault" })));
    expect(screen.getByTestId("reset-error").textContent).toMatch(/does not answer/);
  });

  it("tells an unknown fault and a worker that does not answer apart", () => {
    const odd = { ...latched, faults: ["NEW_BIT"], last_stall: null, fault_at: null, responding: false } as UnitStatus;
    render(<FaultBanner unitId={1} status={odd} onChange={() => {}} reset={vi.fn()} />);
    expect(screen.getByTestId("fault-explained").textContent).toMatch(/new bit: a fault this dashboard does not know/);
    expect(screen.getByTestId("fault-not-responding").textContent).toMatch(/disconnect and connect/);
    expect(screen.queryByTestId("fault-when")).toBeNull();
  });

  it("does not call a stall recorded long after the latch its cause", () => {
    const later = { ...latched, last_stall_at: new Date(Date.parse(latched.fault_at!) + 90_000).toISOString() } as UnitStatus;
    render(<FaultBanner unitId={1} status={later} onChange={() => {}} reset={vi.fn()} />);
    const text = screen.getByTestId("fault-stall").textContent ?? "";
    expect(text).toMatch(/latest recorded stall \(after the latch/);
    expect(text).not.toMatch(/the cause/);
  });

  it("writes a time of day", () => {
    expect(whenText("2026-12-22T05:59:30Z")).toBe(new Date("2026-12-22T05:59:30Z").toLocaleTimeString());
    expect(whenText("not a time")).toBe("not a time");
  });
});
