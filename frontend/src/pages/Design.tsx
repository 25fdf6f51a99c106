import { useCallback, useEffect, useState } from "react";
import { api, getToken, must, type Run, type Unit } from "../api/client";
import { EnvelopePlot } from "../components/Envelope";
import { JobPanel, KeyValues, useJobKinds } from "../components/Jobs";
import { WeightEditor } from "../components/WeightEditor";
import {
  checkWeightsForm, errorRegion, formFrom, modelOrders, regionFormFrom, runWeights,
  type FieldErrors, type Region, type WeightsForm,
} from "../lib/weights";
import { LoopCharts, type LoopResponse, type Margins } from "../components/ResultPlots";
import { ErrorNote } from "../components/ui";
import { Defined } from "../components/Defined";
import { BatteryGroups } from "../components/BatteryGroups";
import { BATTERY_METRICS } from "../lib/glossary";
import { parseNumericCsv } from "../lib/csv";
import { specSummary, stepTimeLimitS, type StepSpec } from "../lib/envelope";
import { useStepSpec } from "../api/rules";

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

/** The limit beside each figure (SPEC §2, as the server serves it), for a step of Δ degrees. */
function limits(spec: StepSpec, delta: number) {
  return {
    delay_ms: ["≤", spec.delay_ms],
    step_time_ms: ["≤", stepTimeLimitS(spec, delta) * 1000],
    overshoot_pct: ["≤", spec.overshoot_pct],
    settling_ms: ["≤", spec.settling_ms],
    ss_error_pct: ["<", spec.ss_error_pct],
  } as const;
}
// each metric column: its field, and the item name a failing step lists
const ITEMS = BATTERY_METRICS.map((key) => [key, key.replace(/_(ms|pct)$/, "")] as const);

export function BatteryTable({ spec, steps }: { spec: StepSpec; steps: BatteryStep[] }) {
  return (
    <table className="table compact battery" data-testid="battery-table">
      <thead>
        <tr>
          <th><Defined name="group" /></th><th><Defined name="step" /></th>
          {ITEMS.map(([key]) => <th key={key}><Defined name={key} /></th>)}
          <th><Defined name="pass" /></th>
        </tr>
      </thead>
      <tbody>
        {steps.map((s, i) => {
          const lim = limits(spec, s.to_deg - s.from_deg);
          const failed = new Set(s.fails.map((f) => f.item));
          return (
            <tr key={i} className={s.pass ? "pass" : "fail"}>
              <td>{s.group}</td>
              <td>{s.from_deg}→{s.to_deg}°</td>
              {ITEMS.map(([key, item]) => {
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
function BatteryEnvelopes({ spec, run, steps }: { spec: StepSpec; run: Run; steps: BatteryStep[] }) {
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
    <>
    <p className="muted small">Each step from its command: the angle (green inside, orange outside) within the SPEC §2 envelope (red dashed), the reference dotted.</p>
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
        return <EnvelopePlot key={i} spec={spec} fromDeg={s.from_deg} toDeg={s.to_deg} t_s={t} angleDeg={a} title={`${s.group} ${s.from_deg}→${s.to_deg}°`} />;
      })}
    </div>
    </>
  );
}

function BatteryResult({ run }: { run: Run }) {
  const battery = ((run.result as any)?.evidence?.battery ?? null) as { steps?: BatteryStep[] } | null;
  const steps = battery?.steps ?? [];
  const { spec, error } = useStepSpec();
  const { groups_passed: groups, ...metrics } = (run.metrics ?? {}) as Record<string, unknown>;
  return (
    <div data-testid="battery-result">
      <KeyValues data={metrics} />
      <BatteryGroups groupsPassed={groups as Record<string, unknown> | undefined} steps={steps} />
      {spec ? <p className="muted small">{specSummary(spec)}</p> : <ErrorNote error={error} />}
      {spec && steps.length > 0 && <BatteryTable spec={spec} steps={steps} />}
      {spec && steps.length > 0 && <BatteryEnvelopes spec={spec} run={run} steps={steps} />}
    </div>
  );
}

type Pair = [number, number];
const zmax = (poles?: Pair[]) => (poles?.length ? Math.max(...poles.map(([re, im]) => Math.hypot(re, im))) : null);
const fmtPoles = (poles?: Pair[]) =>
  (poles ?? []).map(([re, im]) => `${re.toFixed(4)}${im ? `${im < 0 ? "−" : "+"}${Math.abs(im).toFixed(4)}j` : ""}`).join(", ");

const FIGURES: [string, string][] = [
  ["gain_margin_db", "gain margin [dB]"],
  ["phase_margin_deg", "phase margin [°]"],
  ["bandwidth_rad_s", "bandwidth [rad/s]"],
  ["reference_bandwidth_rad_s", "reference bandwidth [rad/s]"],
  ["crossover_rad_s", "crossover [rad/s]"],
  ["gain_margin_rad_s", "phase crossover [rad/s]"],
  ["peak_sensitivity_db", "peak |S| [dB]"],
  ["peak_complementary_db", "peak |T| [dB]"],
];

/** The change of a figure: "=" when equal to print precision, else the signed difference (3 digits). */
function Delta({ now, was }: { now: number | null; was: number | null }) {
  if (now == null || was == null) return <td className="muted">—</td>;
  const d = now - was;
  if (Math.abs(d) <= 5e-6 * Math.max(Math.abs(now), Math.abs(was), 1e-12)) return <td className="muted">=</td>;
  return <td className="delta">{`${d > 0 ? "+" : "−"}${Number(Math.abs(d).toPrecision(3))}`}</td>;
}

/** The figures of this design beside the previous one's, with the change. */
function Comparison({ now, was, ids, side }: {
  now: Record<string, any>;
  was: Record<string, any> | null;
  ids: { now: number; was: number | null };
  side: string;
}) {
  const fmt = (v: unknown, d = 4) => (typeof v === "number" ? Number(v.toPrecision(d + 1)).toString() : v == null ? "—" : String(v));
  const rows: [string, number | null, number | null][] = FIGURES.map(([k, label]) => [label, now[k] ?? null, was?.[k] ?? null]);
  rows.push(["closed-loop |z| max", zmax(now.closed_loop_poles), was ? zmax(was.closed_loop_poles) : null]);
  rows.push(["observer |z| max", zmax(now.observer_poles), was ? zmax(was.observer_poles) : null]);
  return (
    <table className="table compact compare" data-testid={`compare-${side}`}>
      <thead>
        <tr>
          <th />
          {was && <th>previous #{ids.was}</th>}
          <th>this design #{ids.now}</th>
          {was && <th>change</th>}
        </tr>
      </thead>
      <tbody>
        {rows.map(([label, n, w]) => (
          <tr key={label}>
            <th>{label}</th>
            {was && <td className="prev">{fmt(w)}</td>}
            <td>{fmt(n)}</td>
            {was && <Delta now={n} was={w} />}
          </tr>
        ))}
        <tr>
          <th>closed-loop poles</th>
          {was && <td className="prev mono">{fmtPoles(was.closed_loop_poles)}</td>}
          <td className="mono" data-testid={`poles-${side}`}>{fmtPoles(now.closed_loop_poles)}</td>
          {was && <td />}
        </tr>
        <tr>
          <th>observer poles</th>
          {was && <td className="prev mono">{fmtPoles(was.observer_poles)}</td>}
          <td className="mono" data-testid={`observer-poles-${side}`}>{fmtPoles(now.observer_poles)}</td>
          {was && <td />}
        </tr>
      </tbody>
    </table>
  );
}

/** Which weights differ between two runs' weights of one region (form text, entry by entry). */
function changedWeights(now: unknown, was: unknown, side: string): string[] | null {
  const a = regionFormFrom(now, side);
  const b = regionFormFrom(was, side);
  if (!a.ok || !b.ok) return null;
  const out: string[] = [];
  for (const part of ["controller", "observer"] as const) {
    const x = a.value[part] as unknown as Record<string, string | string[]>;
    const y = b.value[part] as unknown as Record<string, string | string[]>;
    for (const k of Object.keys(x)) {
      const name = k === "alpha" ? `${part} α` : k === "q" ? `${part} q` : k;
      if (Array.isArray(x[k])) {
        (x[k] as string[]).forEach((v, i) => {
          if (v !== (y[k] as string[])[i]) out.push(`${name}[${i + 1}] ${(y[k] as string[])[i] ?? "—"} → ${v}`);
        });
      } else if (x[k] !== y[k]) out.push(`${name} ${y[k]} → ${x[k]}`);
    }
  }
  return out;
}

function DesignResult({ run, previous }: { run: Run; previous: Run | null }) {
  const m = (run.metrics ?? {}) as Record<string, any>;
  const pm = (previous?.metrics ?? null) as Record<string, any> | null;
  const weights = ((run.result as any)?.controller ?? {}) as Record<string, any>;
  const prevWeights = ((previous?.result as any)?.controller ?? {}) as Record<string, any>;
  return (
    <div data-testid="design-result">
      {previous && (
        <p className="muted small">
          Design #{run.id} beside the previous design #{previous.id}: previous figures in grey, its curves grey and dashed.
        </p>
      )}
      {["above", "below"].map((side) => {
        if (!m[side]) return null;
        const now = m[side] as Record<string, any>;
        const was = (pm?.[side] ?? null) as Record<string, any> | null;
        const changed = was ? changedWeights(weights[side]?.weights, prevWeights[side]?.weights, side) : null;
        return (
          <div key={side}>
            <h3>{side} the dead-zone</h3>
            <div className="grid-compare">
              <Comparison now={now} was={was} ids={{ now: run.id, was: previous?.id ?? null }} side={side} />
              <div>
                <Weights w={weights[side]?.weights} />
                {changed && (
                  <p className="small" data-testid={`weights-changed-${side}`}>
                    {changed.length ? <>changed from #{previous!.id}: <span className="mono">{changed.join("; ")}</span></> : <span className="muted">same weights as #{previous!.id}</span>}
                  </p>
                )}
              </div>
            </div>
            {now.loop ? (
              <LoopCharts loop={now.loop as LoopResponse} side={side} previous={(was?.loop as LoopResponse | undefined) ?? null} labels={{ now: `#${run.id}`, previous: `#${previous?.id}` }} margins={now as Margins} />
            ) : (
              <p className="muted small">This run has no loop response (it predates it).</p>
            )}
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

/** Identification run, weight preset and the weights; "Design" runs the job with them. */
function DesignWorkbench({ unit }: { unit: Unit | null }) {
  const { kinds } = useJobKinds();
  const presets = ((kinds?.find((k) => k.name === "design")?.inputs_schema.properties?.weights as { presets?: Record<string, Record<string, unknown>> } | undefined)?.presets) ?? {};
  const [done, setDone] = useState<Run[] | null>(null);
  const [loadError, setLoadError] = useState<string | null>(null);
  const [identId, setIdentId] = useState<number | null>(null);
  const [source, setSource] = useState("");
  const [form, setForm] = useState<WeightsForm | null>(null);
  const [fillError, setFillError] = useState<string | null>(null);
  const [errors, setErrors] = useState<FieldErrors>({});
  const [apiErrors, setApiErrors] = useState<Partial<Record<Region, string>>>({});
  const [identError, setIdentError] = useState<string | null>(null);

  const reload = useCallback(() => {
    if (!unit) return;
    must(api.GET("/api/runs", { params: { query: { unit_id: unit.id, status: "done" } } })).then(
      (list) => setDone([...list].sort((a, b) => b.id - a.id)),
      (e: Error) => setLoadError(e.message),
    );
  }, [unit]);
  useEffect(reload, [reload]);

  const idents = (done ?? []).filter((r) => r.kind === "identification");
  const designs = (done ?? []).filter((r) => r.kind === "design" && runWeights(r.result));
  const sources: [string, string][] = [
    ...Object.keys(presets).map((name): [string, string] => [`preset:${name}`, `preset: ${name}`]),
    ...designs.slice(0, 8).map((r): [string, string] => [`run:${r.id}`, `design run #${r.id}`]),
  ];

  function fill(key: string) {
    setSource(key);
    setErrors({});
    const [kind, name] = key.split(":");
    const w = kind === "preset" ? presets[name] : runWeights(designs.find((r) => String(r.id) === name)?.result);
    const f = w ? formFrom(w) : { ok: false as const, error: `no weights in ${key}` };
    if (f.ok) {
      setForm(f.value);
      setFillError(null);
    } else setFillError(f.error);
  }

  // first fill: the weights of the latest design (what the page shows), else the first preset;
  // the identification run that design used, else the latest one
  useEffect(() => {
    if (form || !done || !kinds) return;
    const latest = designs[0];
    if (latest) fill(`run:${latest.id}`);
    else if (Object.keys(presets).length) fill(`preset:${Object.keys(presets)[0]}`);
    const used = Number((latest?.inputs as Record<string, unknown> | undefined)?.identification_run_id);
    setIdentId(idents.find((r) => r.id === used)?.id ?? idents[0]?.id ?? null);
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [done, kinds]);

  const orders = modelOrders(idents.find((r) => r.id === identId)?.result);

  const collect = () => {
    setIdentError(null);
    if (identId === null) {
      setIdentError("pick a done identification run (run one on the Identify page)");
      return null;
    }
    if (!form) return null;
    const c = checkWeightsForm(form, orders);
    if (!c.ok) {
      setErrors(c.errors);
      return null;
    }
    setErrors({});
    return { identification_run_id: identId, weights: c.value };
  };
  const claimsError = useCallback((msg: string) => errorRegion(msg) !== null || /identification_run_id/.test(msg), []);
  const onError = useCallback((msg: string | null) => {
    setApiErrors({});
    setIdentError(null);
    if (!msg) return;
    const region = errorRegion(msg);
    if (region) setApiErrors({ [region]: msg });
    else if (/identification_run_id/.test(msg)) setIdentError(msg);
  }, []);
  const onRun = useCallback((run: Run | null) => {
    if (run?.status === "failed" && run.error) {
      const region = errorRegion(run.error);
      if (region) setApiErrors({ [region]: run.error });
    }
  }, []);

  const editor = (
    <div className="workbench">
      <div className="row wrap">
        <label>
          identification run
          <select value={identId ?? ""} onChange={(e) => setIdentId(e.target.value ? Number(e.target.value) : null)} data-testid="design-ident">
            {!idents.length && <option value="">none done yet</option>}
            {idents.map((r) => {
              const o = modelOrders(r.result);
              return <option key={r.id} value={r.id}>#{r.id} (orders {o.above ?? "?"}/{o.below ?? "?"})</option>;
            })}
          </select>
        </label>
        <ErrorNote error={identError} testId="design-ident-error" />
        <label>
          weights from
          <select value={source} onChange={(e) => fill(e.target.value)} data-testid="weights-preset">
            {!source && <option value="">—</option>}
            {sources.map(([k, label]) => <option key={k} value={k}>{label}</option>)}
          </select>
        </label>
        <ErrorNote error={fillError ?? loadError} testId="weights-preset-error" />
        <span className="muted small grow">
          Q1 + α·q·qᵀ weighs [x; x_i] (x_i: the integral of the control error), R1 + α·q·qᵀ the
          process noise on [x; x_e] (x_e: the input disturbance). Edit, then Design: the result shows
          beside the previous one.
        </span>
      </div>
      {form ? (
        <WeightEditor form={form} onChange={setForm} errors={errors} apiErrors={apiErrors} orders={orders} />
      ) : (
        <p className="muted">loading the presets…</p>
      )}
    </div>
  );

  return (
    <JobPanel
      unit={unit}
      title="Controller design (LQG above / below)"
      kindNames={["design"]}
      hidden={["identification_run_id", "weights"]}
      editor={editor}
      collect={collect}
      claimsError={claimsError}
      onError={onError}
      onRun={onRun}
      onDone={reload}
      startLabel="Design"
      render={(run, previous) => <DesignResult run={run} previous={previous} />}
    />
  );
}

export function DesignPage({ unit }: { unit: Unit | null }) {
  return (
    <div className="page">
      <DesignWorkbench key={unit?.id ?? "none"} unit={unit} />
      <JobPanel unit={unit} title="Step battery (SPEC §3)" kindNames={["battery"]} render={(run) => <BatteryResult run={run} />} />
    </div>
  );
}
