import { useEffect, useState } from "react";
import { getToken, type Run, type Unit } from "../api/client";
import { EnvelopePlot } from "../components/Envelope";
import { JobPanel, KeyValues } from "../components/Jobs";
import { LoopCharts, type LoopResponse } from "../components/ResultPlots";
import { ErrorNote } from "../components/ui";
import { parseNumericCsv } from "../lib/csv";
import { DEG_PER_PERCENT, settlingBandDeg, stepTimeLimitS } from "../lib/envelope";

interface BatteryStep {
  group: string;
  from_deg: number;
  to_deg: number;
  delay_ms: number | null;
  step_time_ms: number | null;
  overshoot_pct: number;
  settling_ms: number | null;
  ss_error_pct: number;
  pass: boolean;
  fails: { item: string }[];
}

/** The limit beside each figure (SPEC §2), for a step of Δ degrees. */
function limits(delta: number) {
  return {
    delay_ms: ["≤", 20],
    step_time_ms: ["≤", stepTimeLimitS(delta) * 1000],
    overshoot_pct: ["≤", 5],
    settling_ms: ["≤", 200],
    ss_error_pct: ["<", 0.1],
  } as const;
}
const ITEMS = [
  ["delay_ms", "delay [ms]", "delay"],
  ["step_time_ms", "step time [ms]", "step_time"],
  ["overshoot_pct", "overshoot [%]", "overshoot"],
  ["settling_ms", "settling [ms]", "settling"],
  ["ss_error_pct", "ss error [%angle]", "ss_error"],
] as const;

function BatteryTable({ steps }: { steps: BatteryStep[] }) {
  return (
    <table className="table compact battery" data-testid="battery-table">
      <thead>
        <tr>
          <th>group</th><th>step</th>
          {ITEMS.map(([, label]) => <th key={label}>{label}</th>)}
          <th>result</th>
        </tr>
      </thead>
      <tbody>
        {steps.map((s, i) => {
          const lim = limits(s.to_deg - s.from_deg);
          const failed = new Set(s.fails.map((f) => f.item));
          return (
            <tr key={i} className={s.pass ? "pass" : "fail"}>
              <td>{s.group}</td>
              <td>{s.from_deg}→{s.to_deg}°</td>
              {ITEMS.map(([key, , item]) => {
                const v = s[key];
                const bad = failed.has(item) || failed.has(key);
                return (
                  <td key={key} className={bad ? "cell-fail" : "cell-pass"}>
                    {v == null ? "never" : Number(v).toFixed(key === "ss_error_pct" ? 3 : 1)}
                    <span className="limit"> {lim[key][0]} {lim[key][1]}</span>
                  </td>
                );
              })}
              <td>{s.pass ? "pass" : "FAIL"}</td>
            </tr>
          );
        })}
      </tbody>
    </table>
  );
}

/** Each battery step's window from the run's trace (CSV), drawn in its envelope. */
function BatteryEnvelopes({ run, steps }: { run: Run; steps: BatteryStep[] }) {
  const [trace, setTrace] = useState<Record<string, Float64Array> | null>(null);
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    if (!run.has_trace) return;
    fetch(`/api/runs/${run.id}/trace?format=csv`, { headers: { Authorization: `Bearer ${getToken()}` } })
      .then(async (r) => {
        if (!r.ok) throw new Error(`trace: ${r.status} ${await r.text()}`);
        setTrace(parseNumericCsv(await r.text()));
      })
      .catch((e: Error) => setError(e.message));
  }, [run.id, run.has_trace]);
  if (!run.has_trace) return <p className="muted">This run has no trace to draw.</p>;
  if (error) return <ErrorNote error={error} />;
  if (!trace) return <p className="muted">loading the trace…</p>;
  const idx = trace.step_index;
  const y = trace.sensor1_deg ?? trace.angle_deg;
  const ref = trace.reference_deg;
  if (!idx || !y || !ref) return <ErrorNote error="the trace lacks step_index, sensor1_deg or reference_deg" />;
  return (
    <div className="envelopes">
      {steps.map((s, i) => {
        // the step window starts where this step's reference first equals its target
        let k0 = -1;
        for (let k = 0; k < idx.length; k++) if (idx[k] === i && ref[k] === s.to_deg) { k0 = k; break; }
        if (k0 < 0) return null;
        const t: number[] = [];
        const a: number[] = [];
        for (let k = k0; k < idx.length && idx[k] === i; k++) {
          t.push((k - k0) / 1000);
          a.push(y[k]);
        }
        return <EnvelopePlot key={i} fromDeg={s.from_deg} toDeg={s.to_deg} t_s={t} angleDeg={a} title={`${s.group} ${s.from_deg}→${s.to_deg}°`} />;
      })}
    </div>
  );
}

function BatteryResult({ run }: { run: Run }) {
  const battery = ((run.result as any)?.evidence?.battery ?? null) as { steps?: BatteryStep[] } | null;
  const steps = battery?.steps ?? [];
  return (
    <div data-testid="battery-result">
      <KeyValues data={run.metrics} />
      <p className="muted small">
        Limits (SPEC §2): delay ≤ 20 ms to 10 %; step time 10→90 % ≤ 20/40/60 ms for |Δ| &lt; 3, 3…10, &gt; 10 %angle;
        overshoot ≤ 5 %; settling ≤ 200 ms into ±max(2 % of |Δ|, {(0.1 * DEG_PER_PERCENT).toFixed(2)}°)
        (e.g. ±{settlingBandDeg(6).toFixed(2)}° for 6°); steady-state error &lt; 0.10 %angle.
      </p>
      {steps.length > 0 && <BatteryTable steps={steps} />}
      {steps.length > 0 && <BatteryEnvelopes run={run} steps={steps} />}
    </div>
  );
}

function DesignResult({ run }: { run: Run }) {
  const m = (run.metrics ?? {}) as Record<string, any>;
  const weights = ((run.result as any)?.controller ?? {}) as Record<string, any>;
  return (
    <div data-testid="design-result">
      {["above", "below"].map((side) => {
        if (!m[side]) return null;
        const { loop, L, K, closed_loop_poles, observer_poles, ...figures } = m[side] as Record<string, any>;
        return (
          <div key={side}>
            <h3>{side} the dead-zone</h3>
            <div className="grid2">
              <div>
                <KeyValues data={figures} />
                <Weights w={weights[side]?.weights} />
              </div>
              <div>
                <Poles title="closed-loop poles" poles={closed_loop_poles} />
                <Poles title="observer poles" poles={observer_poles} />
              </div>
            </div>
            {loop ? <LoopCharts loop={loop as LoopResponse} side={side} /> : <p className="muted small">This run has no loop response (it predates it).</p>}
          </div>
        );
      })}
    </div>
  );
}

/** A matrix as diag(…) when it is diagonal, else its rows. */
function matrix(m: unknown): string {
  if (!Array.isArray(m)) return typeof m === "number" ? Number(m.toPrecision(4)).toString() : JSON.stringify(m);
  if (!Array.isArray(m[0])) return `[${(m as number[]).map((v) => Number(v.toPrecision(4))).join(", ")}]`;
  const rows = m as number[][];
  const diagonal = rows.every((r, i) => r.every((v, j) => i === j || v === 0));
  if (diagonal) return `diag(${rows.map((r, i) => Number(r[i].toPrecision(4))).join(", ")})`;
  return rows.map((r) => `[${r.map((v) => Number(v.toPrecision(4))).join(", ")}]`).join(" ");
}

function Weights({ w }: { w?: Record<string, Record<string, unknown>> }) {
  if (!w) return null;
  const rows: [string, unknown][] = [
    ["Q1 (state)", w.controller?.Q1],
    ["Q2 (input)", w.controller?.Q2],
    ["α · q (controller)", `${w.controller?.alpha} · ${matrix(w.controller?.q)}`],
    ["R1 (process noise)", w.observer?.R1],
    ["R2 (measurement)", w.observer?.R2],
    ["α · q (observer)", `${w.observer?.alpha} · ${matrix(w.observer?.q)}`],
  ];
  return (
    <table className="kv small" data-testid="weights">
      <tbody>
        {rows.map(([k, v]) => (
          <tr key={k}><th>{k}</th><td className="mono">{typeof v === "string" ? v : matrix(v)}</td></tr>
        ))}
      </tbody>
    </table>
  );
}

function Poles({ title, poles }: { title: string; poles?: [number, number][] }) {
  if (!poles?.length) return null;
  return (
    <table className="kv small">
      <tbody>
        <tr><th>{title}</th><td>{poles.map(([re, im]) => `${re.toFixed(4)}${im ? `${im < 0 ? "−" : "+"}${Math.abs(im).toFixed(4)}j` : ""}`).join(", ")}</td></tr>
        <tr><th>{title.replace(" poles", "")} |z| max</th><td>{Math.max(...poles.map(([re, im]) => Math.hypot(re, im))).toFixed(4)}</td></tr>
      </tbody>
    </table>
  );
}

export function DesignPage({ unit }: { unit: Unit | null }) {
  return (
    <div className="page">
      <JobPanel unit={unit} title="Controller design (LQG above / below)" kindNames={["design"]} render={(run) => <DesignResult run={run} />} />
      <JobPanel unit={unit} title="Step battery (SPEC §3)" kindNames={["battery"]} render={(run) => <BatteryResult run={run} />} />
    </div>
  );
}
