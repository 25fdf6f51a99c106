import { useCallback, useEffect, useMemo, useRef, useState } from "react";
import type { AlignedData, Options } from "uplot";
import { api, must, type Unit, type UnitStatus } from "../api/client";
import { closeText, openTelemetry } from "../lib/ws";
import { Plot } from "../components/Plot";
import { Card, ErrorNote, RoleButton } from "../components/ui";
import { View3D } from "../components/View3D";
import { Recorder } from "../components/Recorder";
import { FaultBanner } from "../components/FaultBanner";
import { Defined } from "../components/Defined";
import { GLOSSARY } from "../lib/glossary";
import { minMaxDecimate } from "../lib/decimate";
import { ColumnRing } from "../lib/ring";
import { GapTracker, LIVE_SERIES, type TelemetryBatch } from "../lib/telemetry";
import { checkReference, checkVoltage } from "../lib/validate";

const WINDOWS_S = [1, 5, 30] as const;
const DECIMATION = 2; // 500 samples/s to the browser
const RING_CAPACITY = Math.ceil((WINDOWS_S[WINDOWS_S.length - 1] * 1000 * 1.5) / DECIMATION);
const fmtValue = (unit: string) => (_u: unknown, v: number | null) => (v == null ? "—" : `${v.toFixed(2)} ${unit}`);

const PLOT_OPTIONS: Omit<Options, "width" | "height"> = {
  scales: {
    x: { time: false },
    // at least 2° tall, so sensor noise (≈0.05°) does not fill the plot at rest
    deg: { range: (_u, min, max) => (max - min < 2 ? [(min + max) / 2 - 1, (min + max) / 2 + 1] : [min - 0.5, max + 0.5]) },
    v: { range: [-12.5, 12.5] },
  },
  // short legend labels (the live values change their width); definitions in their tooltips
  series: [
    { label: "time [s]", value: fmtValue("s") },
    { label: "reference [°]", stroke: "#e8a33d", width: 2, scale: "deg", dash: [6, 4], value: fmtValue("°") },
    { label: "sensor 1 [°]", stroke: "#3b82f6", width: 1.5, scale: "deg", value: fmtValue("°") },
    { label: "sensor 2 [°]", stroke: "#22c55e", width: 1, scale: "deg", value: fmtValue("°") },
    { label: "voltage [V]", stroke: "#ef4444", width: 1, scale: "v", value: fmtValue("V") },
  ],
  axes: [
    { stroke: "#9aa4b2", grid: { stroke: "#2a3140" }, label: "time since the view opened [s]", values: (_u, ticks) => ticks.map((t) => `${Number(t.toFixed(2))}`) },
    { scale: "deg", label: "angle [°]", stroke: "#9aa4b2", grid: { stroke: "#2a3140" } },
    { scale: "v", side: 1, label: "voltage [V]", stroke: "#9aa4b2", grid: { show: false } },
  ],
  legend: { live: true }, // the cursor reads every trace's value and the time
  cursor: { drag: { x: false, y: false } },
};

type WsState = "connecting" | "live" | "reconnecting" | "not connected";

/** Follows /ws/units/{id}/telemetry, reconnecting with back-off; rows go to `ring`. */
function useTelemetry(unitId: number | null, ring: ColumnRing) {
  const [state, setState] = useState<WsState>("connecting");
  const [detail, setDetail] = useState<string>("");
  const [gaps, setGaps] = useState(0);
  const [rate, setRate] = useState(0);
  const last = useRef<(number | null)[]>([]);

  useEffect(() => {
    if (unitId === null) return;
    let ws: WebSocket | null = null;
    let stopped = false;
    let retry = 0;
    let timer: ReturnType<typeof setTimeout> | undefined;
    const tracker = new GapTracker(DECIMATION);
    let counted = 0;
    const rateTimer = setInterval(() => {
      setRate(counted * DECIMATION);
      counted = 0;
    }, 1000);
    ring.clear();

    const open = () => {
      setState(retry === 0 ? "connecting" : "reconnecting");
      ws = openTelemetry(unitId, DECIMATION);
      let offset: number | null = null;
      tracker.reset();
      ws.onmessage = (ev) => {
        const batch = JSON.parse(ev.data as string) as TelemetryBatch;
        if (batch.type !== "telemetry") return;
        retry = 0;
        setState("live");
        setDetail("");
        const rows = tracker.rows(batch);
        if (!rows.length) return;
        if (offset === null) {
          // x is wall-clock time: t_s of this connection shifted so its newest sample is now;
          // a reconnect therefore leaves a visible gap for the time nothing arrived.
          offset = Date.now() / 1000 - rows[rows.length - 1].row.t_s;
          const first = rows[0].row.t_s + offset;
          if (ring.length && first <= ring.lastX) offset += ring.lastX - first + 0.001;
          if (ring.length) ring.pushGap((ring.lastX + rows[0].row.t_s + offset) / 2);
        }
        let gapCount = 0;
        for (const { row, gapBefore } of rows) {
          const x = row.t_s + offset;
          if (gapBefore) {
            ring.pushGap(x - 0.0005);
            gapCount++;
          }
          ring.push(x, row.values);
        }
        counted += rows.length;
        last.current = rows[rows.length - 1].row.values;
        if (gapCount) setGaps((g) => g + gapCount);
      };
      ws.onclose = (ev) => {
        if (stopped) return;
        if (ring.length) {
          ring.pushGap(ring.lastX + 0.001);
          if (offset !== null) setGaps((g) => g + 1); // this connection had data: a gap starts
        }
        setDetail(closeText(ev));
        setState(ev.code === 4409 ? "not connected" : "reconnecting");
        retry++;
        timer = setTimeout(open, Math.min(5000, 500 * 2 ** Math.min(retry, 4)));
      };
    };
    open();
    return () => {
      stopped = true;
      clearTimeout(timer);
      clearInterval(rateTimer);
      ws?.close();
    };
  }, [unitId, ring]);

  return { state, detail, gaps, rate, last };
}

export function LivePage({ unit }: { unit: Unit | null }) {
  const ring = useMemo(() => new ColumnRing(RING_CAPACITY, LIVE_SERIES.length), []);
  const unitId = unit?.id ?? null;
  const { state, detail, gaps, rate, last } = useTelemetry(unitId, ring);
  const [data, setData] = useState<AlignedData>([[], [], [], [], []]);
  const [readout, setReadout] = useState<(number | null)[]>([]);
  const [status, setStatus] = useState<UnitStatus | null>(null);
  const [statusError, setStatusError] = useState<string | null>(null);

  const [windowS, setWindowS] = useState<number>(5);
  const [frozen, setFrozen] = useState(false);
  const viewStart = useRef<number | null>(null);
  useEffect(() => {
    if (frozen) return; // the ring keeps filling; the plot holds what it shows
    const t = setInterval(() => {
      const w = ring.window(windowS);
      if (w[0].length && viewStart.current === null) viewStart.current = w[0][0];
      const start = viewStart.current ?? 0;
      const shifted = [w[0].map((x) => x - start), ...w.slice(1)] as typeof w;
      setData(minMaxDecimate(shifted, 800) as AlignedData);
      setReadout([...last.current]);
    }, 100);
    return () => clearInterval(t);
  }, [ring, last, windowS, frozen]);

  const pollStatus = useCallback(async () => {
    if (unitId === null) return;
    try {
      setStatus(await must(api.GET("/api/units/{unit_id}/status", { params: { path: { unit_id: unitId } } })));
      setStatusError(null);
    } catch (e) {
      setStatusError((e as Error).message);
    }
  }, [unitId]);

  useEffect(() => {
    pollStatus();
    const t = setInterval(pollStatus, 1000);
    return () => clearInterval(t);
  }, [pollStatus]);

  if (!unit) return <div className="page muted">Register or pick a unit first (Units page).</div>;

  return (
    <div className="page">
      {status && (status.faults ?? []).length > 0 && (
        <FaultBanner unitId={unit.id} status={status} onChange={setStatus} />
      )}
      <Card
        title={`Live — ${unit.serial}`}
        right={
          <span className={`pill ${state === "live" ? "ok" : "bad"}`} data-testid="ws-state">
            {state}
            {detail && state !== "live" ? `: ${detail}` : ""}
          </span>
        }
      >
        <Plot options={PLOT_OPTIONS} data={data} height={300} testId="live-plot" />
        <div className="readouts" data-testid="readouts">
          {LIVE_SERIES.map((name, i) => (
            <span key={name}>
              <Defined name={name} />:{" "}
              <b data-testid={`readout-${name}`}>{readout[i] == null ? "—" : (readout[i] as number).toFixed(2)}</b>
            </span>
          ))}
          <span className="muted rate">
            {rate} samples/s · {gaps} gap{gaps === 1 ? "" : "s"} shown
          </span>
        </div>
        <div className="row wrap">
          <label className="inline">
            window
            <select value={windowS} onChange={(e) => setWindowS(Number(e.target.value))} data-testid="live-window">
              {WINDOWS_S.map((w) => <option key={w} value={w}>{w} s</option>)}
            </select>
          </label>
          <button className={frozen ? "" : "ghost"} onClick={() => setFrozen(!frozen)} data-testid="live-freeze">
            {frozen ? "Resume" : "Freeze"}
          </button>
          <span className="muted small">{frozen ? "frozen: the stream goes on; move the cursor over the plot to read each trace" : "move the cursor over the plot to read each trace and the time"}</span>
        </div>
        <Recorder
          unitId={unit.id}
          reason={
            !(status?.connected && status.alive)
              ? "the unit is not connected (Units page → Connect)"
              : (status.faults ?? []).length > 0
                ? "a fault is latched: reset it first (the banner above)"
                : null
          }
        />
      </Card>
      <div className="grid2">
        <Controls unitId={unit.id} status={status} onStatus={setStatus} />
        <View3D unitId={unit.id} />
      </div>
      <Health status={status} error={statusError} />
    </div>
  );
}

function Controls({ unitId, status, onStatus }: { unitId: number; status: UnitStatus | null; onStatus(s: UnitStatus): void }) {
  const [reference, setReference] = useState("20");
  const [voltage, setVoltage] = useState("0");
  const [errors, setErrors] = useState<Record<string, string | null>>({});
  const connected = Boolean(status?.connected && status.alive);
  const notConnected = connected ? null : "the unit is not connected (Units page → Connect)";
  // an error the condition caused (a latched fault, no connection) goes when the condition does
  const faulted = (status?.faults ?? []).length > 0;
  useEffect(() => {
    if (!faulted && connected) setErrors({});
  }, [faulted, connected]);

  async function run(key: string, call: () => Promise<UnitStatus>) {
    setErrors((e) => ({ ...e, [key]: null }));
    try {
      onStatus(await call());
    } catch (err) {
      setErrors((e) => ({ ...e, [key]: (err as Error).message }));
    }
  }
  const path = { params: { path: { unit_id: unitId } } };
  const mode = (m: "off" | "closed_loop" | "voltage") =>
    run("mode", () => must(api.POST("/api/units/{unit_id}/mode", { ...path, body: { mode: m } })));
  const stepTo = (key: string, angle: number) => {
    setReference(String(angle));
    return run(key, () => must(api.POST("/api/units/{unit_id}/step", { ...path, body: { angle_deg: angle } })));
  };
  const current = status?.reference_deg ?? 20;
  const pairs: [string, string, number, number][] = [
    ["small", "Small step (2°)", 20, 22],
    ["large", "Large step (30°)", 30, 60],
    ["through", "Through the dead-zone", 14, 20],
  ];

  return (
    <Card title="Control">
      <div className="row">
        <span>Mode:</span>
        <div className="seg" data-testid="mode-switch">
          {(["off", "closed_loop", "voltage"] as const).map((m) => (
            <RoleButton
              key={m}
              action="run.create"
              reason={notConnected}
              className={status?.mode === m ? "on" : ""}
              onClick={() => mode(m)}
              data-testid={`mode-${m}`}
            >
              {m === "off" ? "Off" : m === "closed_loop" ? "Closed loop" : "Voltage"}
            </RoleButton>
          ))}
        </div>
        <span className="muted" data-testid="mode-now" title={GLOSSARY.mode.definition}>now: {status?.mode ? status.mode.replace(/_/g, " ") : "—"}</span>
        <ErrorNote error={errors.mode} />
      </div>
      <form
        className="row"
        onSubmit={(e) => {
          e.preventDefault();
          const c = checkReference(reference);
          if (!c.ok) return setErrors((x) => ({ ...x, ref: c.error }));
          stepTo("ref", c.value);
        }}
      >
        <label>
          Reference [°]
          <input value={reference} onChange={(e) => setReference(e.target.value)} size={6} data-testid="reference-input" />
        </label>
        <RoleButton action="run.create" reason={notConnected} type="submit" data-testid="reference-go">
          Go
        </RoleButton>
        <ErrorNote error={errors.ref} testId="reference-error" />
      </form>
      <div className="row wrap">
        {pairs.map(([key, label, a, b]) => (
          <RoleButton
            key={key}
            action="run.create"
            reason={notConnected}
            title={`alternates ${a}° ↔ ${b}°`}
            onClick={() => stepTo(key, Math.abs(current - a) < 1e-6 ? b : a)}
            data-testid={`step-${key}`}
          >
            {label}: → {Math.abs(current - a) < 1e-6 ? b : a}°
          </RoleButton>
        ))}
        <ErrorNote error={errors.small ?? errors.large ?? errors.through} testId="step-error" />
      </div>
      <form
        className="row"
        onSubmit={(e) => {
          e.preventDefault();
          const c = checkVoltage(voltage);
          if (!c.ok) return setErrors((x) => ({ ...x, volt: c.error }));
          run("volt", () => must(api.POST("/api/units/{unit_id}/voltage", { ...path, body: { voltage_v: c.value } })));
        }}
      >
        <label>
          Open-loop voltage [V]
          <input value={voltage} onChange={(e) => setVoltage(e.target.value)} size={6} />
        </label>
        <RoleButton action="run.create" reason={notConnected} type="submit">
          Apply
        </RoleButton>
        <ErrorNote error={errors.volt} />
      </form>
    </Card>
  );
}

function ms(v: number | null | undefined) {
  return v == null ? "—" : `${(v * 1000).toFixed(3)} ms`;
}

function Health({ status, error }: { status: UnitStatus | null; error: string | null }) {
  const h = status?.health;
  return (
    <Card title="Loop health">
      <ErrorNote error={error} />
      {!h ? (
        <p className="muted">{status?.connected ? "waiting for the worker…" : "not connected"}</p>
      ) : (
        <table className="kv" data-testid="health">
          <tbody>
            <tr><th><Defined name="period_s">pacing</Defined></th><td>{h.pacing}, {ms(h.period_s)} period</td></tr>
            <tr><th><Defined name="lateness_p50_s">lateness p50</Defined> / <Defined name="lateness_p99_s">p99</Defined> / <Defined name="lateness_max_s">max</Defined></th><td>{ms(h.lateness_p50_s)} / <b data-testid="lateness-p99">{ms(h.lateness_p99_s)}</b> / {ms(h.lateness_max_s)}</td></tr>
            <tr><th><Defined name="overruns">overruns (longest run)</Defined></th><td className={h.overruns ? "warn" : ""}>{h.overruns} ({h.longest_overrun_run})</td></tr>
            <tr><th><Defined name="compute_max_s">compute max</Defined></th><td>{ms(h.compute_max_s)}</td></tr>
            <tr><th><Defined name="ticks">ticks</Defined></th><td>{h.ticks.toLocaleString()}</td></tr>
            <tr><th><Defined name="watchdog_trips">watchdog trips</Defined></th><td className={h.watchdog_trips ? "bad" : ""}>{h.watchdog_trips}</td></tr>
            <tr><th>control law</th><td>{status?.has_law ? "loaded" : "none"}</td></tr>
          </tbody>
        </table>
      )}
    </Card>
  );
}
