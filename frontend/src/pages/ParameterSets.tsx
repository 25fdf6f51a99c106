import { Fragment, useCallback, useEffect, useState } from "react";
import {
  api, download, must, type AuditEvent, type Diff, type ParameterSet, type ParameterSetSummary, type Run, type Schemas, type Unit,
} from "../api/client";
import { rawJson } from "../api/client";
import { Card, ErrorNote, RoleButton } from "../components/ui";
import { diffRows, formatValue, valueAt, withValue } from "../lib/diff";
import { checkComment, checkEdge, parseNumber } from "../lib/validate";
import { humanize, labelOf, pathLabel } from "../lib/labels";
import { findTerm, pathDefinition } from "../lib/glossary";
import { Defined } from "../components/Defined";

type ReviewPage = Schemas["ReviewOut"];

const when = (s: string | null | undefined) => (s ? new Date(s).toLocaleString() : "—");

export function ParameterSetsPage({ unit, refreshUnits }: { unit: Unit | null; refreshUnits(): Promise<void> }) {
  const [sets, setSets] = useState<ParameterSetSummary[]>([]);
  const [selected, setSelected] = useState<number | null>(null);
  const [history, setHistory] = useState<AuditEvent[]>([]);
  const [error, setError] = useState<string | null>(null);
  const unitId = unit?.id ?? null;

  const load = useCallback(async () => {
    if (unitId === null) return;
    try {
      const p = { params: { path: { unit_id: unitId } } };
      const [list, hist] = await Promise.all([
        must(api.GET("/api/units/{unit_id}/parameter-sets", p)),
        must(api.GET("/api/units/{unit_id}/history", p)),
      ]);
      setSets(list);
      setHistory(hist);
      setError(null);
      setSelected((cur) => {
        if (cur !== null && list.some((s) => s.id === cur)) return cur;
        const proposed = [...list].reverse().find((s) => s.status === "proposed");
        return (proposed ?? list[list.length - 1])?.id ?? null;
      });
    } catch (e) {
      setError((e as Error).message);
    }
  }, [unitId]);

  useEffect(() => {
    load();
  }, [load]);

  if (!unit) return <div className="page muted">Pick a unit first.</div>;
  const approved = sets.find((s) => s.status === "approved") ?? null;
  const reload = async () => {
    await load();
    await refreshUnits();
  };

  return (
    <div className="page">
      <ErrorNote error={error} />
      <div className="grid-sets">
        <Card title={`Parameter sets — ${unit.serial}`}>
          <table className="table compact" data-testid="sets-table">
            <thead>
              <tr><th>Ver.</th><th>Status</th><th>By</th><th>Comment</th></tr>
            </thead>
            <tbody>
              {sets.length === 0 && (
                <tr><td colSpan={4} className="muted">No parameter sets yet.</td></tr>
              )}
              {[...sets].reverse().map((s) => (
                <tr
                  key={s.id}
                  className={s.id === selected ? "selected clickable" : "clickable"}
                  onClick={() => setSelected(s.id)}
                  data-testid={`set-row-v${s.version}`}
                >
                  <td>v{s.version}</td>
                  <td><span className={`status ${s.status}`}>{s.status}</span></td>
                  <td>{s.approved_by ?? s.rejected_by ?? s.proposed_by ?? s.created_by}</td>
                  <td className="clip">{s.review_comment ?? s.comment}</td>
                </tr>
              ))}
            </tbody>
          </table>
        </Card>
        {selected !== null && <SetDetail key={selected} setId={selected} onChange={reload} />}
      </div>
      <ProposeForm unitId={unit.id} approvedId={approved?.id ?? null} onDone={reload} />
      <WorkingDraft unitId={unit.id} onDone={reload} />
      <Card title="Audit trail">
        <table className="table compact" data-testid="audit-table">
          <thead>
            <tr><th>When</th><th>Who</th><th>Action</th><th>Version</th><th>Reason</th><th>Hash</th></tr>
          </thead>
          <tbody>
            {[...history].reverse().map((e) => (
              <tr key={e.id}>
                <td>{when(e.at)}</td>
                <td>{e.actor_name} <span className="muted">({e.actor_role})</span></td>
                <td>{e.action}</td>
                <td>{e.version ? `v${e.version}` : ""}</td>
                <td className="clip">{e.reason ?? ""}</td>
                <td className="mono muted">{e.event_hash.slice(0, 10)}</td>
              </tr>
            ))}
          </tbody>
        </table>
      </Card>
    </div>
  );
}

interface Summary {
  battery: {
    passed: number | boolean | null;
    total: number | null;
    controller?: string | null;
    temperature_c?: number | null;
    failing: { group: string | null; from_deg: number | null; to_deg: number | null; items: string[] }[];
  } | null;
  battery_steps: number;
  limit_cycle: Record<string, unknown> | null;
  models: Record<string, { fit_percent?: number | null; validation?: Record<string, unknown> | null }>;
  margins: (Record<string, Record<string, number | null>> & { run_id?: number }) | null;
  sections: Record<string, { origins: Record<string, number>; run_ids: number[]; not_measured: string[]; source?: string | null }>;
  problems: string[];
  warnings: string[];
}

const num = (v: unknown, digits = 3) => (typeof v === "number" ? Number(v.toPrecision(digits)).toString() : "—");

/** The review page's head: what the set was measured on, where each section came from. */
function EvidenceSummary({ summary }: { summary: Summary }) {
  const b = summary.battery;
  const total = b?.total ?? null;
  const passedAll = b !== null && (typeof b.passed === "boolean" ? b.passed : b.passed === total);
  const lc = summary.limit_cycle;
  const simulated = lc?.simulated as { amplitude_deg?: number } | undefined;
  return (
    <div className="evidence-summary" data-testid="evidence-summary">
      <h3>Evidence</h3>
      <table className="kv small">
        <tbody>
          <tr>
            <th><Defined name="battery_passed">step battery</Defined></th>
            <td data-testid="evidence-battery">
              {b === null ? (
                <span className="bad">none — run the step battery on this set's law</span>
              ) : (
                <>
                  <b className={passedAll ? "good" : "bad"}>
                    {typeof b.passed === "boolean" ? (b.passed ? "passed" : "failed") : `${b.passed}/${total}`}
                  </b>{" "}
                  {total !== null && total < summary.battery_steps && <span className="muted">(only {total} of the {summary.battery_steps} steps)</span>}
                  {b.controller && <span className="muted"> · controller {b.controller}</span>}
                  {b.temperature_c != null && <span className="muted"> · <Defined name="temperature_c">{b.temperature_c} °C</Defined></span>}
                  {b.failing.length > 0 && (
                    <ul data-testid="evidence-failing">
                      {b.failing.map((f, i) => (
                        <li key={i}>
                          {f.group} step {num(f.from_deg)} → {num(f.to_deg)}°: {f.items.join("; ") || "failed"}
                        </li>
                      ))}
                    </ul>
                  )}
                </>
              )}
            </td>
          </tr>
          <tr>
            <th><Defined name="amplitude_deg">limit cycle</Defined></th>
            <td>{lc ? `predicted ${Array.isArray(lc.predicted) ? (lc.predicted as unknown[]).length : "—"} crossing(s); simulated amplitude ${num(simulated?.amplitude_deg)}°` : <span className="muted">not analysed</span>}</td>
          </tr>
          {(["above", "below"] as const).map((r) => {
            const m = summary.models[r];
            const mg = summary.margins?.[r];
            return (
              <tr key={r}>
                <th>{r} the dead-zone</th>
                <td>
                  <Defined name="fit_percent">model fit</Defined> {m ? `${num(m.fit_percent)} %` : "—"}
                  {m?.validation && typeof m.validation.fr_max_db_vs_fra === "number" && <> · <Defined name="fr_max_db_vs_fra">gain error vs FRA</Defined> {num(m.validation.fr_max_db_vs_fra)} dB</>}
                  {m?.validation && typeof m.validation.residual_acf_ok === "boolean" && <> · <Defined name="residual_acf_ok">residuals</Defined> {m.validation.residual_acf_ok ? "white" : "not white"}</>}
                  {mg && <> · <Defined name="gain_margin_db">gain margin</Defined> {num(mg.gain_margin_db)} dB · <Defined name="phase_margin_deg">phase margin</Defined> {num(mg.phase_margin_deg)}°</>}
                </td>
              </tr>
            );
          })}
        </tbody>
      </table>
      <h3>Where each section came from</h3>
      <table className="table compact small" data-testid="evidence-origins">
        <thead><tr><th>Section</th><th>From</th><th>Not measured</th></tr></thead>
        <tbody>
          {Object.entries(summary.sections).map(([name, s]) => (
            <tr key={name} data-testid={`origin-${name}`}>
              <td>{findTerm(name) ? <Defined name={name}>{labelOf(name)}</Defined> : labelOf(name)}</td>
              <td>{Object.entries(s.origins).map(([o, n]) => `${o} (${n})`).join(", ") || "—"}{s.source ? ` · ${s.source}` : ""}</td>
              <td className={s.not_measured.length ? "bad" : "muted"}>{s.not_measured.map(labelOf).join(", ") || "—"}</td>
            </tr>
          ))}
        </tbody>
      </table>
      {summary.warnings.length > 0 && (
        <ul className="muted small" data-testid="evidence-warnings">
          {summary.warnings.map((w) => <li key={w} title={w}>{humanize(w)}</li>)}
        </ul>
      )}
    </div>
  );
}

function DiffTable({ diff, version }: { diff: Diff; version: number }) {
  const rows = diffRows(diff.changes);
  const params = rows.filter((r) => !r.evidence);
  const evidence = rows.filter((r) => r.evidence);
  const body = (list: typeof rows) => {
    let lastSection = "";
    return list.map((r) => {
      const head = r.section !== lastSection;
      lastSection = r.section;
      return (
        <Fragment key={`${r.section}.${r.key}`}>
          {head && <tr className="section"><td colSpan={4}>{findTerm(r.section) ? <Defined name={r.section}>{labelOf(r.section)}</Defined> : labelOf(r.section)}</td></tr>}
          <tr className={r.kind} data-testid={`diff-${r.section}.${r.key}`}>
            <td className="mono" title={pathDefinition(`${r.section}.${r.key}`) ?? `${r.section}.${r.key}`} data-undefined={pathDefinition(`${r.section}.${r.key}`) ? undefined : `${r.section}.${r.key}`}>
              {r.key ? pathLabel(r.key) : labelOf(r.section)}
            </td>
            <td className="old">{r.old}</td>
            <td className="new">{r.new}</td>
            <td>{r.relative === null ? r.kind : `${r.relative >= 0 ? "+" : ""}${(r.relative * 100).toFixed(2)} %`}</td>
          </tr>
        </Fragment>
      );
    });
  };
  const head = (
    <thead>
      <tr><th>Parameter</th><th>{diff.base_version ? `v${diff.base_version} (approved)` : "approved"}</th><th>v{version}</th><th>Δ</th></tr>
    </thead>
  );
  return (
    <>
      <h3>Changes against {diff.base_version ? `approved v${diff.base_version}` : "nothing (no approved set)"}</h3>
      <p className="muted small" data-testid="diff-tolerance">
        {params.length} parameter change(s), {evidence.length} evidence change(s); {diff.unchanged ?? 0} unchanged value(s) hidden
        (numbers equal within {diff.tolerance_rel ?? 0} relative count as unchanged)
      </p>
      {diff.base_version ? (
        <table className="table compact diff" data-testid="diff-table">
          {head}
          <tbody>
            {params.length === 0 && <tr><td colSpan={4} className="muted">no parameter changes</td></tr>}
            {body(params)}
          </tbody>
        </table>
      ) : (
        <details className="collapsed" data-testid="diff-table">
          <summary>no approved set to compare with: all {params.length} parameter values are new</summary>
          <table className="table compact diff">{head}<tbody>{body(params)}</tbody></table>
        </details>
      )}
      {evidence.length > 0 && (
        <details className="collapsed" data-testid="diff-evidence">
          <summary>evidence changes ({evidence.length}) — what the set was scored on</summary>
          <table className="table compact diff">{head}<tbody>{body(evidence)}</tbody></table>
        </details>
      )}
    </>
  );
}

function SetDetail({ setId, onChange }: { setId: number; onChange(): Promise<void> }) {
  const [set, setSet] = useState<ParameterSet | null>(null);
  const [page, setPage] = useState<ReviewPage | null>(null);
  const [comment, setComment] = useState("");
  const [override, setOverride] = useState("");
  const [errors, setErrors] = useState<Record<string, string | null>>({});
  const [note, setNote] = useState<string | null>(null);

  const load = useCallback(() => {
    const p = { params: { path: { set_id: setId } } };
    Promise.all([must(api.GET("/api/parameter-sets/{set_id}", p)), must(api.GET("/api/parameter-sets/{set_id}/review", p))]).then(
      ([s, r]) => {
        setSet(s);
        setPage(r);
      },
      (e: Error) => setErrors({ load: e.message }),
    );
  }, [setId]);
  useEffect(load, [load]);

  if (!set || !page) return <Card title="…"><ErrorNote error={errors.load} /></Card>;
  const summary = page.summary as unknown as Summary;
  const failing = !page.approval.spec_ok;
  const whyNot = page.approval.why_not ?? null;
  const refused = failing && page.approval.policy === "refuse" ? `the evidence fails the specification (${page.approval.problems.join("; ")}); this station does not approve such sets` : null;

  async function review(verdict: "approve" | "reject") {
    const c = checkComment(comment);
    if (!c.ok) return setErrors({ review: c.error });
    const body: { comment: string; override_reason?: string } = { comment: c.value };
    if (verdict === "approve" && failing) {
      const o = checkComment(override);
      if (!o.ok) return setErrors({ review: `the evidence fails the specification: approving needs an override reason (${o.error})` });
      body.override_reason = o.value;
    }
    setErrors({});
    try {
      const path = verdict === "approve" ? "/api/parameter-sets/{set_id}/approve" : "/api/parameter-sets/{set_id}/reject";
      const s = await must(api.POST(path, { params: { path: { set_id: setId }, header: { "if-match": set!.etag } }, body }));
      setSet({ ...set!, ...s });
      setNote(`v${s.version} ${s.status}`);
      setComment("");
      setOverride("");
      load();
      await onChange();
    } catch (e) {
      setErrors({ review: (e as Error).message });
    }
  }

  async function activate() {
    try {
      const out = await rawJson<{ version: number; law: string; controller: string }>("POST", `/api/parameter-sets/${setId}/activate`);
      setNote(`v${out.version} active on the unit (${out.controller}, ${out.law})`);
      setErrors({});
    } catch (e) {
      setErrors({ activate: (e as Error).message });
    }
  }

  async function exportAs(fmt: "json" | "dcm" | "cdf") {
    try {
      const name = await download(`/api/parameter-sets/${setId}/export/${fmt}`, `set-${setId}.${fmt}`);
      setNote(`downloaded ${name}`);
      setErrors({});
    } catch (e) {
      setErrors({ export: (e as Error).message });
    }
  }

  return (
    <Card
      title={`v${set.version} · ${set.status}`}
      right={<span className="mono muted small" title="content hash">{set.content_hash.slice(0, 12)}</span>}
    >
      <table className="kv small">
        <tbody>
          <tr><th>created</th><td>{set.created_by ?? "—"}, {when(set.created_at)}</td></tr>
          <tr><th>proposed</th><td>{set.proposed_by ?? "—"}, {when(set.proposed_at)} {set.comment ? `“${set.comment}”` : ""}</td></tr>
          <tr><th>reviewed</th><td>{set.approved_by ?? set.rejected_by ?? "—"} {set.review_comment ? `“${set.review_comment}”` : ""}</td></tr>
          <tr><th>from runs</th><td>{set.source_run_ids.length ? set.source_run_ids.map((r) => `#${r}`).join(", ") : "—"}</td></tr>
        </tbody>
      </table>
      <EvidenceSummary summary={summary} />
      <div className="review">
        {failing && (
          <p className="error" data-testid="spec-problems">
            The evidence fails the specification: {page.approval.problems.join("; ")}.
          </p>
        )}
        <div className="row wrap">
          <label className="grow">
            Review comment (required)
            <input value={comment} onChange={(e) => setComment(e.target.value)} data-testid="review-comment" placeholder="why" />
          </label>
          {failing && !refused && page.approval.may_review && (
            <label className="grow override">
              Override: approve although it fails — reason (audited)
              <input value={override} onChange={(e) => setOverride(e.target.value)} data-testid="override-reason" placeholder="why approving it anyway is right" />
            </label>
          )}
        </div>
        <div className="row wrap">
          <RoleButton action="parameter_set.review" reason={whyNot ?? refused} onClick={() => review("approve")} data-testid="approve">
            {failing && page.approval.may_review ? "Approve with override" : "Approve"}
          </RoleButton>
          <RoleButton action="parameter_set.review" reason={whyNot} className="danger" onClick={() => review("reject")} data-testid="reject">
            Reject
          </RoleButton>
          <ErrorNote error={errors.review} testId="review-error" />
        </div>
      </div>
      <div className="row wrap">
        <span>Export:</span>
        {(["json", "dcm", "cdf"] as const).map((f) => (
          <button key={f} className="ghost" onClick={() => exportAs(f)} data-testid={`export-${f}`}>
            {f.toUpperCase()}
          </button>
        ))}
        <ErrorNote error={errors.export} />
        <RoleButton
          action="parameter_set.review"
          reason={set.status !== "approved" ? "only the approved set can be activated" : null}
          onClick={activate}
          data-testid="activate"
        >
          Activate on the unit
        </RoleButton>
        <ErrorNote error={errors.activate} testId="activate-error" />
        {note && <span className="ok" data-testid="set-note">{note}</span>}
      </div>
      <DiffTable diff={page.diff} version={set.version} />
    </Card>
  );
}

const EDITABLE = [
  ["dead_zone.b_l_v", "b_l [V]"],
  ["dead_zone.b_u_v", "b_u [V]"],
] as const;

function ProposeForm({ unitId, approvedId, onDone }: { unitId: number; approvedId: number | null; onDone(): Promise<void> }) {
  const [base, setBase] = useState<ParameterSet | null>(null);
  const [values, setValues] = useState<Record<string, string>>({});
  const [limp, setLimp] = useState("");
  const [comment, setComment] = useState("");
  const [doc, setDoc] = useState("");
  const [errors, setErrors] = useState<Record<string, string | null>>({});
  const [note, setNote] = useState<string | null>(null);

  useEffect(() => {
    if (approvedId === null) return setBase(null);
    must(api.GET("/api/parameter-sets/{set_id}", { params: { path: { set_id: approvedId } } })).then((s) => {
      setBase(s);
      setValues(Object.fromEntries(EDITABLE.map(([p]) => [p, formatValue(valueAt(s.content, p))])));
      setLimp(formatValue(valueAt(s.content, "dead_zone.limp_home_deg")));
    });
  }, [approvedId]);

  async function propose() {
    if (!base) return;
    let content = base.content as Record<string, unknown>;
    for (const [p] of EDITABLE) {
      const c = checkEdge(values[p] ?? "", p.endsWith("b_u_v") ? "b_u_v" : "b_l_v");
      if (!c.ok) return setErrors({ edit: c.error });
      content = withValue(content, p, c.value);
    }
    const parsed = parseNumber(limp, "limp-home");
    if (!parsed.ok) return setErrors({ edit: parsed.error });
    const l = parsed.value;
    if (l < -0.5 || l > 90) return setErrors({ edit: `limp-home must be within −0.5…90°, got ${l}°` });
    content = withValue(content, "dead_zone.limp_home_deg", l);
    const c = checkComment(comment);
    if (!c.ok) return setErrors({ edit: `a proposal needs a comment: ${c.error}` });
    try {
      const s = await must(
        api.POST("/api/units/{unit_id}/parameter-sets", { params: { path: { unit_id: unitId } }, body: { content, comment: comment.trim() } }),
      );
      setNote(`proposed v${s.version}`);
      setErrors({});
      await onDone();
    } catch (e) {
      setErrors({ edit: (e as Error).message });
    }
  }

  async function importDoc() {
    try {
      JSON.parse(doc);
    } catch (e) {
      return setErrors({ import: `not JSON: ${(e as Error).message}` });
    }
    try {
      const s = await must(
        api.POST("/api/units/{unit_id}/parameter-sets/import", { params: { path: { unit_id: unitId } }, body: { document: doc, comment: comment.trim() } }),
      );
      setNote(`imported as v${s.version}`);
      setErrors({});
      setDoc("");
      await onDone();
    } catch (e) {
      setErrors({ import: (e as Error).message });
    }
  }

  return (
    <Card title="Propose a new version">
      {base ? (
        <div className="row wrap" data-testid="propose-form">
          <span className="muted">From approved v{base.version}:</span>
          {EDITABLE.map(([p, label]) => (
            <label key={p}>
              {label}
              <input size={7} value={values[p] ?? ""} onChange={(e) => setValues({ ...values, [p]: e.target.value })} data-testid={`edit-${p}`} />
            </label>
          ))}
          <label>
            limp-home [°]
            <input size={7} value={limp} onChange={(e) => setLimp(e.target.value)} />
          </label>
          <label className="grow">
            Comment (required)
            <input value={comment} onChange={(e) => setComment(e.target.value)} data-testid="propose-comment" />
          </label>
          <RoleButton action="parameter_set.propose" onClick={propose} data-testid="propose">
            Propose
          </RoleButton>
          <ErrorNote error={errors.edit} testId="propose-error" />
        </div>
      ) : (
        <p className="muted">No approved set to start from: import a JSON export, or propose from a finished run.</p>
      )}
      <div className="row wrap">
        <label className="grow">
          Import a JSON export
          <textarea rows={2} value={doc} onChange={(e) => setDoc(e.target.value)} placeholder='{"format": …}' />
        </label>
        <RoleButton action="parameter_set.propose" onClick={importDoc} disabled={!doc.trim()}>
          Import &amp; propose
        </RoleButton>
        <ErrorNote error={errors.import} />
      </div>
      {note && <p className="ok" data-testid="propose-note">{note}</p>}
    </Card>
  );
}

/** The unit's working draft: finished runs merge into it, then it is proposed with a comment. */
function WorkingDraft({ unitId, onDone }: { unitId: number; onDone(): Promise<void> }) {
  const [runs, setRuns] = useState<Run[]>([]);
  const [draft, setDraft] = useState<ParameterSet | null>(null);
  const [comment, setComment] = useState("");
  const [errors, setErrors] = useState<Record<string, string | null>>({});
  const [note, setNote] = useState<string | null>(null);
  const load = useCallback(() => {
    must(api.GET("/api/runs", { params: { query: { unit_id: unitId, status: "done" } } })).then(setRuns, () => {});
    api.GET("/api/units/{unit_id}/working-draft", { params: { path: { unit_id: unitId } } }).then((r) => setDraft(r.data ?? null));
  }, [unitId]);
  useEffect(load, [load]);
  async function add(id: number) {
    try {
      const s = await must(api.POST("/api/runs/{run_id}/propose", { params: { path: { run_id: id } }, body: { comment: "", propose: false } }));
      setNote(`run #${id} merged into working draft v${s.version}${s.merge_notes?.length ? ` (${s.merge_notes.join("; ")})` : ""}`);
      setErrors({});
      load();
      await onDone();
    } catch (e) {
      setErrors({ [`run-${id}`]: (e as Error).message });
    }
  }
  async function propose() {
    if (!draft) return;
    const c = checkComment(comment);
    if (!c.ok) return setErrors({ propose: `a proposal needs a comment: ${c.error}` });
    try {
      const s = await must(api.POST("/api/parameter-sets/{set_id}/propose", { params: { path: { set_id: draft.id }, header: { "if-match": draft.etag } }, body: { comment: c.value } }));
      setNote(`proposed v${s.version}`);
      setErrors({});
      setComment("");
      load();
      await onDone();
    } catch (e) {
      setErrors({ propose: (e as Error).message });
    }
  }
  const proposable = runs.filter((r) => r.result && Object.keys(r.result).length);
  const pending = draft
    ? Object.entries(draft.content as Record<string, Record<string, unknown>>)
        .filter(([, sec]) => Array.isArray(sec?.not_measured) && (sec.not_measured as unknown[]).length)
        .map(([name, sec]) => `${labelOf(name)}: ${(sec.not_measured as string[]).map(labelOf).join(", ")}`)
    : [];
  return (
    <Card title="Working draft">
      {draft ? (
        <div data-testid="working-draft">
          <p>
            Draft v{draft.version} from runs {draft.source_run_ids.map((r) => `#${r}`).join(", ") || "—"}.
            {pending.length ? " Not measured yet (data sheet values):" : " Every section measured."}
          </p>
          {pending.length > 0 && <ul className="muted small">{pending.map((p) => <li key={p}>{p}</li>)}</ul>}
          <div className="row wrap">
            <label className="grow">
              Proposal comment (required)
              <input value={comment} onChange={(e) => setComment(e.target.value)} data-testid="draft-comment" />
            </label>
            <RoleButton action="parameter_set.propose" onClick={propose} data-testid="draft-propose">Propose the draft</RoleButton>
            <ErrorNote error={errors.propose} testId="draft-error" />
          </div>
        </div>
      ) : (
        <p className="muted">No working draft yet: add a finished run and it starts from the approved set (or the data sheet, marked not measured).</p>
      )}
      {proposable.length > 0 && (
        <table className="table compact">
          <thead><tr><th>Run</th><th>Kind</th><th>Finished</th><th>Sections</th><th /></tr></thead>
          <tbody>
            {proposable.map((r) => (
              <tr key={r.id}>
                <td>#{r.id}</td>
                <td>{labelOf(r.kind)}</td>
                <td>{when(r.finished_at)}</td>
                <td className="small">{Object.keys((r.result as Record<string, unknown>).content ?? r.result ?? {}).map(labelOf).join(", ")}</td>
                <td>
                  <RoleButton action="parameter_set.create" onClick={() => add(r.id)} data-testid={`add-run-${r.id}`}>
                    Add to working draft
                  </RoleButton>
                  <ErrorNote error={errors[`run-${r.id}`]} />
                </td>
              </tr>
            ))}
          </tbody>
        </table>
      )}
      {note && <p className="ok" data-testid="draft-note">{note}</p>}
    </Card>
  );
}
