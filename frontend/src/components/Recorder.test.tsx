// @vitest-environment jsdom
import { act, cleanup, fireEvent, render, screen } from "@testing-library/react";
import { afterEach, describe, expect, it, vi } from "vitest";
import type { Run } from "../api/client";
import { Recorder, type RecorderClient } from "./Recorder";

// the server's role table, as GET /api/roles serves it (the backend's tests check this copy)
vi.mock("../auth", async () => {
  const served = (await import("../lib/fixtures/rules.json")).default;
  return { useAuth: () => ({ user: { id: 1, name: "olga", role: "operator" }, roles: served.roles }) };
});

function run(status: Run["status"], extra: Partial<Run> = {}): Run {
  return {
    id: 7,
    unit_id: 1,
    kind: "recording",
    status,
    created_at: "",
    started_at: null,
    finished_at: null,
    error: null,
    has_trace: false,
    inputs: {},
    metrics: {},
    progress_percent: 0,
    result: null,
    ...extra,
  } as Run;
}

function fakeClient(): RecorderClient & { calls: string[] } {
  const calls: string[] = [];
  return {
    calls,
    start: vi.fn(async (unitId: number, maxS: number) => {
      calls.push(`start ${unitId} ${maxS}`);
      return run("running");
    }),
    stop: vi.fn(async (runId: number) => {
      calls.push(`stop ${runId}`);
      return run("done", { has_trace: true, metrics: { samples: 1234, duration_s: 1.234, lost: 0 } });
    }),
    get: vi.fn(async () => run("running")),
    running: vi.fn(async () => []),
    download: vi.fn(async (path: string) => {
      calls.push(`download ${path}`);
      return "run-7.mf4";
    }),
  };
}

afterEach(cleanup);

describe("the live view's recorder", () => {
  it("records, stops, then offers the trace as MDF4 and CSV", async () => {
    const client = fakeClient();
    render(<Recorder unitId={1} reason={null} client={client} />);
    expect(screen.queryByTestId("record-mdf4")).toBeNull();
    fireEvent.change(screen.getByTestId("record-max"), { target: { value: "10" } });
    await act(async () => fireEvent.click(screen.getByTestId("record-start")));
    expect(client.calls).toEqual(["start 1 10"]);
    expect(screen.getByTestId("record-state").textContent).toContain("run #7");
    expect(screen.queryByTestId("record-start")).toBeNull();
    await act(async () => fireEvent.click(screen.getByTestId("record-stop")));
    expect(client.calls).toEqual(["start 1 10", "stop 7"]);
    expect(screen.getByTestId("record-saved").textContent).toContain("1234 samples, 1.23 s");
    expect(screen.getByTestId("record-mdf4").getAttribute("href")).toBe("/api/runs/7/trace?format=mdf4");
    await act(async () => fireEvent.click(screen.getByTestId("record-csv")));
    expect(client.calls.at(-1)).toBe("download /api/runs/7/trace?format=csv");
    expect(screen.getByTestId("record-start")).toBeTruthy(); // ready for the next one
  });

  it("picks up a recording that runs from before the page opened, to stop it", async () => {
    const client = fakeClient();
    client.running = vi.fn(async () => [run("running", { id: 3, kind: "battery" }), run("running", { id: 9 })]);
    await act(async () => {
      render(<Recorder unitId={1} reason={null} client={client} />);
    });
    expect(client.running).toHaveBeenCalledWith(1);
    expect(screen.getByTestId("record-state").textContent).toContain("run #9");
    await act(async () => fireEvent.click(screen.getByTestId("record-stop")));
    expect(client.calls).toEqual(["stop 9"]);
  });

  it("cannot record while the unit is not connected, and says why", () => {
    render(<Recorder unitId={1} reason="the unit is not connected" client={fakeClient()} />);
    const button = screen.getByTestId("record-start") as HTMLButtonElement;
    expect(button.disabled).toBe(true);
    expect(screen.getByTestId("record-start-why").textContent).toBe("the unit is not connected");
  });

  it("records while a step job runs on the unit (a recording holds no job slot)", async () => {
    const client = fakeClient();
    client.running = vi.fn(async () => [run("running", { id: 4, kind: "step" })]);
    await act(async () => {
      render(<Recorder unitId={1} reason={null} client={client} />);
    });
    expect(screen.queryByTestId("record-state")).toBeNull(); // the step is not a recording
    const button = screen.getByTestId("record-start") as HTMLButtonElement;
    expect(button.disabled).toBe(false);
    expect(screen.queryByTestId("record-start-why")).toBeNull();
    await act(async () => fireEvent.click(button));
    expect(client.calls).toEqual(["start 1 60"]);
    expect(screen.getByTestId("record-state").textContent).toContain("run #7");
  });

  it("shows the server's refusal next to the control (one recording per unit)", async () => {
    const client = fakeClient();
    client.start = vi.fn(async () => {
      throw new Error("409 unit 1 already has job 9 (recording) running; wait for it or cancel it");
    });
    render(<Recorder unitId={1} reason={null} client={client} />);
    await act(async () => fireEvent.click(screen.getByTestId("record-start")));
    expect(screen.getByTestId("record-error").textContent).toContain("job 9 (recording)");
    expect(screen.getByTestId("record-start")).toBeTruthy();
  });

  it("clears an error the condition caused once the condition is gone", async () => {
    const client = fakeClient();
    client.start = vi.fn(async () => {
      throw new Error("409 unit 1: fault latched (supervisor: 10 consecutive missed deadlines (> 3))");
    });
    const { rerender } = render(<Recorder unitId={1} reason={null} client={client} />);
    await act(async () => fireEvent.click(screen.getByTestId("record-start")));
    expect(screen.getByTestId("record-error").textContent).toContain("fault latched");
    rerender(<Recorder unitId={1} reason="a fault is latched: reset it first" client={client} />);
    expect(screen.getByTestId("record-start-why").textContent).toContain("reset it first");
    rerender(<Recorder unitId={1} reason={null} client={client} />); // reset
    expect(screen.queryByTestId("record-error")).toBeNull();
  });

  it("notices a recording that ended at its cap", async () => {
    vi.useFakeTimers();
    try {
      const client = fakeClient();
      client.get = vi.fn(async () => run("done", { has_trace: true, metrics: { samples: 10000, duration_s: 10, lost: 0 } }));
      render(<Recorder unitId={1} reason={null} client={client} />);
      await act(async () => fireEvent.click(screen.getByTestId("record-start")));
      await act(async () => {
        await vi.advanceTimersByTimeAsync(1100);
      });
      expect(screen.getByTestId("record-saved").textContent).toContain("10000 samples");
      expect(client.stop).not.toHaveBeenCalled();
    } finally {
      vi.useRealTimers();
    }
  });
});
