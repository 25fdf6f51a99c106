import { useCallback, useEffect, useRef, useState, type ReactNode } from "react";
import { api, must, rawJson, type Run, type Unit } from "../api/client";
import { Card, ErrorNote, NotAvailable, Progress, RoleButton } from "./ui";
import { checkBounded, checkComment, type Checked } from "../lib/validate";
import { labelOf } from "../lib/labels";
import { findTerm } from "../lib/glossary";
import { Defined } from "./Defined";

export interface JobKind {
  name: string;
  summary: string;
  target: string;
  inputs_schema: {
    properties?: Record<string, JsonSchema>;
    required?: string[];
  };
}
interface JsonSchema {
  type?: string;
  enum?: unknown[];
  anyOf?: JsonSchema[];
  items?: JsonSchema;
  default?: unknown;
  description?: string;
  minimum?: number;
  maximum?: number;
  exclusiveMinimum?: number;
  exclusiveMaximum?: number;
  const?: unknown;
}

/** A numeric input's text checked against its schema (undefined text: the default). */
function checkInput(name: string, schema: JsonSchema, text: unknown): Checked<number | undefined> {
  if (text === undefined) return { ok: true, value: undefined };
  if (typeof text === "number") return { ok: true, value: text };
  const s = flat(schema);
  return checkBounded(String(text), labelOf(name), {
    integer: s.type === "integer",
    minimum: s.minimum,
    maximum: s.maximum,
    exclusiveMinimum: s.exclusiveMinimum,
    exclusiveMaximum: s.exclusiveMaximum,
  });
}

/** Typed inputs from the form's texts, or the first field's error. */
export function typedInputs(kind: JobKind, values: Record<string, unknown>): Checked<Record<string, unknown>> {
  const props = kind.inputs_schema.properties ?? {};
  const out: Record<string, unknown> = {};
  for (const [name, v] of Object.entries(values)) {
    const s = props[name] ? flat(props[name]) : null;
    if (s && (s.type === "integer" || s.type === "number")) {
      const c = checkInput(name, props[name], v);
      if (!c.ok) return c;
      if (c.value !== undefined) out[name] = c.value;
    } else if (v !== undefined) out[name] = v;
  }
  return { ok: true, value: out };
}

/** The job kinds the server runs (GET /api/jobs/kinds), null while they load. */
export function useJobKinds() {
  const [kinds, setKinds] = useState<JobKind[] | null>(null);
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    rawJson<JobKind[]>("GET", "/api/jobs/kinds").then(setKinds, (e: Error) => setError(e.message));
  }, []);
  return { kinds, error };
}

function flat(schema: JsonSchema): JsonSchema {
  // pydantic writes `x: T | None` as anyOf [T, null]
  if (schema.anyOf) {
    const real = schema.anyOf.find((s) => s.type !== "null");
    return { ...real, default: schema.default, description: schema.description };
  }
  return schema;
}

/** A picker of the unit's done runs (for `*_run_id` inputs) or its parameter sets. */
function IdPicker({ unitId, name, value, onChange }: { unitId: number; name: string; value: unknown; onChange(v: unknown): void }) {
  const [options, setOptions] = useState<{ id: number; label: string }[]>([]);
  useEffect(() => {
    if (name === "parameter_set_id") {
      must(api.GET("/api/units/{unit_id}/parameter-sets", { params: { path: { unit_id: unitId } } })).then(
        (list) => setOptions([...list].reverse().map((p) => ({ id: p.id, label: `v${p.version} ${p.status}${p.comment ? ` — ${p.comment.slice(0, 40)}` : ""}` }))),
        () => {},
      );
    } else {
      must(api.GET("/api/runs", { params: { query: { unit_id: unitId, status: "done" } } })).then(
        (list) => {
          const wanted = name === "identification_run_id" ? (r: Run) => r.kind === "identification" : (r: Run) => Boolean(r.result && "controller" in r.result);
          setOptions(list.filter(wanted).map((r) => ({ id: r.id, label: `#${r.id} ${labelOf(r.kind)}` })));
        },
        () => {},
      );
    }
  }, [unitId, name]);
  return (
    <select value={value === undefined ? "" : String(value)} onChange={(e) => onChange(e.target.value === "" ? undefined : Number(e.target.value))} data-testid={`input-${name}`}>
      <option value="">none</option>
      {options.map((o) => <option key={o.id} value={String(o.id)}>{o.label}</option>)}
    </select>
  );
}

const ID_INPUTS = ["parameter_set_id", "source_run_id", "identification_run_id"];

/** A form for a kind's inputs, from its JSON schema; values are sent as typed JSON. */
function InputsForm({ kind, values, onChange, fixed, hidden, unitId }: {
  kind: JobKind;
  values: Record<string, unknown>;
  onChange(v: Record<string, unknown>): void;
  fixed?: Record<string, unknown>;
  hidden?: string[];
  unitId: number;
}) {
  const props = kind.inputs_schema.properties ?? {};
  return (
    <div className="row wrap">
      {Object.entries(props)
        .filter(([name]) => !(fixed && name in fixed) && !hidden?.includes(name))
        .map(([name, raw]) => {
          const s = flat(raw);
          const v = values[name];
          const set = (x: unknown) => onChange({ ...values, [name]: x });
          let input: ReactNode;
          if (ID_INPUTS.includes(name)) {
            input = <IdPicker unitId={unitId} name={name} value={v} onChange={set} />;
          } else if (s.enum) {
            input = (
              <select value={v === undefined ? "" : String(v)} onChange={(e) => set(e.target.value === "" ? undefined : e.target.value)} data-testid={`input-${name}`}>
                <option value="">default{s.default != null ? ` (${labelOf(String(s.default))})` : ""}</option>
                {s.enum.map((o) => <option key={String(o)} value={String(o)}>{labelOf(String(o))}</option>)}
              </select>
            );
          } else if (s.type === "boolean") {
            input = <input type="checkbox" checked={Boolean(v ?? s.default)} onChange={(e) => set(e.target.checked)} />;
          } else if (s.type === "array" && s.items?.enum) {
            const cur = (v as unknown[] | undefined) ?? [];
            input = (
              <span className="checks">
                {s.items.enum.map((o) => (
                  <label key={String(o)} className="inline">
                    <input type="checkbox" checked={cur.includes(o)} onChange={(e) => {
                      const next = e.target.checked ? [...cur, o] : cur.filter((x) => x !== o);
                      set(next.length ? next : undefined);
                    }} />
                    {String(o)}
                  </label>
                ))}
              </span>
            );
          } else if (s.type === "integer" || s.type === "number") {
            const check = checkInput(name, raw, v);
            input = (
              <>
                <input size={8} inputMode="decimal" value={v === undefined ? "" : String(v)} placeholder={s.default != null ? String(s.default) : ""}
                  aria-invalid={!check.ok} className={check.ok ? "" : "invalid"}
                  onChange={(e) => set(e.target.value.trim() === "" ? undefined : e.target.value)} data-testid={`input-${name}`} />
                {!check.ok && <span className="error small" data-testid={`input-error-${name}`}>{check.error}</span>}
              </>
            );
          } else {
            input = (
              <input size={16} value={v === undefined ? "" : typeof v === "string" ? v : JSON.stringify(v)} placeholder={s.type === "object" ? "JSON" : ""}
                onChange={(e) => {
                  const t = e.target.value;
                  if (s.type !== "object") return set(t || undefined);
                  try { set(t.trim() ? JSON.parse(t) : undefined); } catch { set(t); }
                }} />
            );
          }
          return (
            <label key={name} title={s.description}>
              {labelOf(name)}
              {input}
            </label>
          );
        })}
    </div>
  );
}

/**
 * Start a job of one of `kindNames` on the unit, follow its progress, cancel it, show its
 * result via `render` (with the previous done run of the panel, for comparison), and
 * propose it as a parameter set.
 *
 * A page with its own editor for some inputs passes `editor` (shown above the buttons),
 * `hidden` (those inputs' names), `collect` (their values, or null when the editor's
 * validation failed: nothing is sent), and `claimsError` for the API errors it shows next
 * to its own fields (`onError` hears every start error, `onRun` every run update).
 */
export function JobPanel({
  unit, kindNames, title, fixed, render, onDone, hidden, editor, collect, claimsError, onError, onRun, startLabel,
}: {
  unit: Unit | null;
  kindNames: string[];
  title: string;
  fixed?: Record<string, unknown>;
  render?: (run: Run, previous: Run | null) => ReactNode;
  onDone?: (run: Run) => void;
  hidden?: string[];
  editor?: ReactNode;
  collect?: () => Record<string, unknown> | null;
  claimsError?: (message: string) => boolean;
  onError?: (message: string | null) => void;
  onRun?: (run: Run | null, previous: Run | null) => void;
  startLabel?: string;
}) {
  const { kinds, error } = useJobKinds();
  const [kindName, setKindName] = useState<string | null>(null);
  const [inputs, setInputs] = useState<Record<string, unknown>>({});
  const [run, setRun] = useState<Run | null>(null);
  const [previous, setPrevious] = useState<Run | null>(null);
  const [errors, setErrors] = useState<Record<string, string | null>>({});
  const [proposed, setProposed] = useState<string | null>(null);
  const [proposeComment, setProposeComment] = useState("");
  const timer = useRef<ReturnType<typeof setInterval> | undefined>(undefined);
  const offered = (kinds ?? []).filter((k) => kindNames.includes(k.name));
  const kind = offered.find((k) => k.name === kindName) ?? offered[0];

  const follow = useCallback((id: number) => {
    clearInterval(timer.current);
    timer.current = setInterval(async () => {
      try {
        const r = await rawJson<Run>("GET", `/api/jobs/${id}`);
        setRun(r);
        if (!["queued", "running"].includes(r.status)) {
          clearInterval(timer.current);
          if (r.status === "done") onDone?.(r);
        }
      } catch (e) {
        setErrors({ poll: (e as Error).message });
      }
    }, 400);
  }, [onDone]);

  useEffect(() => () => clearInterval(timer.current), []);
  useEffect(() => onRun?.(run, previous), [run, previous, onRun]);

  // Show the unit's latest job of these kinds when the page opens.
  useEffect(() => {
    if (!unit) return;
    must(api.GET("/api/runs", { params: { query: { unit_id: unit.id } } })).then((list) => {
      const mine = list.filter((r) => kindNames.includes(r.kind));
      const latest = mine[0];
      setPrevious(mine.find((r) => r.id !== latest?.id && r.status === "done") ?? null);
      if (latest) {
        setRun(latest);
        if (["queued", "running"].includes(latest.status)) follow(latest.id);
      }
    }, () => {});
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [unit?.id]);

  if (!unit) return <Card title={title}><p className="muted">Pick a unit first.</p></Card>;
  if (kinds && !offered.length) {
    return <Card title={title}><NotAvailable what={title} looked={`job kind ${kindNames.map((k) => `"${k}"`).join(" or ")} in GET /api/jobs/kinds`} /></Card>;
  }

  async function start() {
    if (!kind || !unit) return;
    setErrors({});
    setProposed(null);
    onError?.(null);
    const own = collect ? collect() : {};
    if (own === null) return; // the editor shows what is wrong
    const typed = typedInputs(kind, inputs);
    if (!typed.ok) return setErrors({ start: typed.error });
    try {
      const body = { kind: kind.name, inputs: { ...typed.value, ...own, ...fixed } };
      const r = await rawJson<Run>("POST", `/api/units/${unit.id}/jobs`, body);
      if (run?.status === "done") setPrevious(run);
      setRun(r);
      follow(r.id);
    } catch (e) {
      const message = (e as Error).message;
      onError?.(message);
      setErrors({ start: claimsError?.(message) ? null : message });
    }
  }
  async function cancel() {
    if (!run) return;
    try {
      setRun(await rawJson<Run>("POST", `/api/jobs/${run.id}/cancel`));
      clearInterval(timer.current);
    } catch (e) {
      setErrors({ cancel: (e as Error).message });
    }
  }
  async function propose(now: boolean) {
    if (!run) return;
    const c = checkComment(proposeComment);
    if (now && !c.ok) return setErrors({ propose: `a proposal needs a comment: ${c.error}` });
    try {
      const body = { comment: c.ok ? c.value : "", propose: now };
      const s = await must(api.POST("/api/runs/{run_id}/propose", { params: { path: { run_id: run.id } }, body }));
      const notes = s.merge_notes?.length ? ` (${s.merge_notes.join("; ")})` : "";
      setProposed(
        now
          ? `proposed as v${s.version} — review it on the Parameter sets page${notes}`
          : `merged into the working draft v${s.version}${notes}`,
      );
      setErrors({});
    } catch (e) {
      setErrors({ propose: (e as Error).message });
    }
  }
  const busy = run !== null && ["queued", "running"].includes(run.status);

  return (
    <Card title={title} right={<ErrorNote error={error} />}>
      {!kinds ? <p className="muted">loading job kinds…</p> : kind && (
        <>
          <div className="row wrap">
            {offered.length > 1 && (
              <label>
                Kind
                <select value={kind.name} onChange={(e) => { setKindName(e.target.value); setInputs({}); }}>
                  {offered.map((k) => <option key={k.name} value={k.name}>{labelOf(k.name)}</option>)}
                </select>
              </label>
            )}
            <span className="muted">{kind.summary} <i>({kind.target})</i></span>
          </div>
          <InputsForm kind={kind} values={inputs} onChange={setInputs} fixed={fixed} hidden={hidden} unitId={unit.id} />
          {editor}
          <div className="row">
            <RoleButton action="run.create" onClick={start} reason={busy ? "a job is running on this unit" : null} data-testid="job-start">
              {startLabel ?? `Start ${labelOf(kind.name)}`}
            </RoleButton>
            <RoleButton action="run.cancel" className="danger" onClick={cancel} reason={busy ? null : "nothing is running"} data-testid="job-cancel">
              Cancel
            </RoleButton>
            <ErrorNote error={errors.start ?? errors.cancel ?? errors.poll} testId="job-error" />
          </div>
        </>
      )}
      {run && (
        <div className="job" data-testid="job">
          <div className="row">
            <span>
              #{run.id} {labelOf(run.kind)}: <b data-testid="job-status">{run.status}</b>
            </span>
            <div className="grow"><Progress percent={run.status === "done" ? 100 : run.progress_percent} /></div>
          </div>
          {run.error && !claimsError?.(run.error) && <ErrorNote error={run.error} />}
          {run.error && claimsError?.(run.error) && <span className="muted small">failed: the message is shown at the control it concerns</span>}
          {run.status === "done" && (
            <>
              {render?.(run, previous?.id !== run.id ? previous : null)}
              {run.result && (
                <div className="row wrap">
                  <label className="grow">
                    Proposal comment (required to propose)
                    <input value={proposeComment} onChange={(e) => setProposeComment(e.target.value)} data-testid="job-propose-comment" placeholder="what this run measured, why it should be used" />
                  </label>
                  <RoleButton action="parameter_set.propose" onClick={() => propose(false)} data-testid="job-add-draft" className="ghost">
                    Add to working draft
                  </RoleButton>
                  <RoleButton action="parameter_set.propose" onClick={() => propose(true)} data-testid="job-propose">
                    Propose as a parameter set
                  </RoleButton>
                  <ErrorNote error={errors.propose} testId="propose-run-error" />
                  {proposed && <span className="ok" data-testid="job-proposed">{proposed}</span>}
                </div>
              )}
            </>
          )}
        </div>
      )}
    </Card>
  );
}

const isObject = (v: unknown): v is Record<string, unknown> => typeof v === "object" && v !== null && !Array.isArray(v);

/** A metric's value as text: numbers to 5 significant digits, flags as yes/no, short lists inline. */
export function metricText(v: unknown): string {
  if (typeof v === "number") return Number(v.toPrecision(5)).toString();
  if (typeof v === "boolean") return v ? "yes" : "no";
  if (v === null || v === undefined) return "—";
  if (Array.isArray(v) && v.every((x) => typeof x !== "object" || x === null)) {
    return v.length <= 8 ? v.map(metricText).join(", ") : `${v.length} values`; // e.g. sides: "below …, above …"
  }
  if (typeof v === "string") return /^[a-z][a-z0-9_]*$/.test(v) ? labelOf(v) : v; // identifiers in words
  return JSON.stringify(v);
}

/**
 * A JSON object's entries as a table: each name with its human label and unit and its
 * definition as a tooltip (the glossary), nested objects and lists of objects as nested
 * tables (up to `depth` levels). A name the glossary lacks is marked `data-undefined` (the
 * e2e test finds none on any page).
 */
export function KeyValues({ data, testId, depth = 2 }: { data: Record<string, unknown> | null | undefined; testId?: string; depth?: number }) {
  if (!data) return null;
  const cell = (v: unknown): ReactNode => {
    if (depth > 0 && isObject(v)) return <KeyValues data={v} depth={depth - 1} />;
    if (depth > 0 && Array.isArray(v) && v.length > 0 && v.every(isObject)) {
      return v.length <= 12 ? v.map((x, i) => <KeyValues key={i} data={x} depth={depth - 1} />) : `${v.length} entries`;
    }
    return metricText(v);
  };
  return (
    <table className="kv small" data-testid={testId}>
      <tbody>
        {Object.entries(data).map(([k, v]) => (
          <tr key={k}>
            <th><MetricName name={k} /></th>
            <td className="clip">{cell(v)}</td>
          </tr>
        ))}
      </tbody>
    </table>
  );
}

/** A metric's name: the glossary's label and unit with its definition, else a readable form marked undefined. */
export function MetricName({ name }: { name: string }) {
  const t = findTerm(name);
  if (t) return <Defined name={name} />;
  return <span data-undefined={name} title={name}>{labelOf(name)}</span>;
}
