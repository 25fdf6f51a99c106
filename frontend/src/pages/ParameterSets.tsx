import { Fragment, useCallback, useEffect, useState } from "react";
import {
  api, download, must, type AuditEvent, type Diff, type ParameterSet, type ParameterSetSummary, type Run, type Unit,
} from "../api/client";
import { useAuth } from "../auth";
import { rawJson } from "../api/client";
import { useOpenApi } from "../api/capabilities";
import { Card, ErrorNote, RoleButton } from "../components/ui";
import { diffRows, formatValue, valueAt, withValue } from "../lib/diff";
import { checkComment, checkEdge } from "../lib/validate";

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
      <RunsToPropose unitId={unit.id} onDone={reload} />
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

function SetDetail({ setId, onChange }: { setId: number; onChange(): Promise<void> }) {
  const { user } = useAuth();
  const [set, setSet] = useState<ParameterSet | null>(null);
  const [diff, setDiff] = useState<Diff | null>(null);
  const [comment, setComment] = useState("");
  const [errors, setErrors] = useState<Record<string, string | null>>({});
  const [note, setNote] = useState<string | null>(null);
  const { spec } = useOpenApi();
  const canActivate = spec ? Boolean(spec.paths["/api/parameter-sets/{set_id}/activate"]) : null;

  useEffect(() => {
    const p = { params: { path: { set_id: setId } } };
    Promise.all([must(api.GET("/api/parameter-sets/{set_id}", p)), must(api.GET("/api/parameter-sets/{set_id}/diff", p))]).then(
      ([s, d]) => {
        setSet(s);
        setDiff(d);
      },
      (e: Error) => setErrors({ load: e.message }),
    );
  }, [setId]);

  if (!set) return <Card title="…"><ErrorNote error={errors.load} /></Card>;

  const own = set.proposed_by !== null && set.proposed_by === user?.name;
  const notProposed = set.status !== "proposed" ? `only a proposed set can be reviewed (this one is ${set.status})` : null;
  const ownReason = own ? "you proposed this set; another engineer must review it" : null;

  async function review(verdict: "approve" | "reject") {
    const c = checkComment(comment);
    if (!c.ok) return setErrors({ review: c.error });
    setErrors({});
    try {
      const path = verdict === "approve" ? "/api/parameter-sets/{set_id}/approve" : "/api/parameter-sets/{set_id}/reject";
      const s = await must(
        api.POST(path, {
          params: { path: { set_id: setId }, header: { "if-match": set!.etag } },
          body: { comment: c.value },
        }),
      );
      setSet({ ...set!, ...s });
      setNote(`v${s.version} ${s.status}`);
      setComment("");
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

  const rows = diff ? diffRows(diff.changes) : [];
  let lastSection = "";
  return (
    <Card
      title={`v${set.version} · ${set.status}`}
      right={<span className="mono muted small" title="content hash">{set.content_hash.slice(0, 12)}</span>}
    >
      <table className="kv small">
        <tbody>
          <tr><th>created</th><td>{set.created_by ?? "—"}, {when(set.created_at)}</td></tr>
          <tr><th>proposed</th><td>{set.proposed_by ?? "—"}, {when(set.proposed_at)}</td></tr>
          <tr><th>reviewed</th><td>{set.approved_by ?? set.rejected_by ?? "—"} {set.review_comment ? `“${set.review_comment}”` : ""}</td></tr>
          <tr><th>from runs</th><td>{set.source_run_ids.length ? set.source_run_ids.map((r) => `#${r}`).join(", ") : "—"}</td></tr>
        </tbody>
      </table>
      <h3>
        Changes against {diff?.base_version ? `approved v${diff.base_version}` : "nothing (no approved set)"}
      </h3>
      <table className="table compact diff" data-testid="diff-table">
        <thead>
          <tr><th>Parameter</th><th>{diff?.base_version ? `v${diff.base_version} (approved)` : "approved"}</th><th>v{set.version}</th><th>Δ</th></tr>
        </thead>
        <tbody>
          {rows.length === 0 && <tr><td colSpan={4} className="muted">no changes</td></tr>}
          {rows.map((r) => {
            const head = r.section !== lastSection;
            lastSection = r.section;
            return (
              <Fragment key={`${r.section}.${r.key}`}>
                {head && <tr className="section"><td colSpan={4}>{r.section}</td></tr>}
                <tr className={r.kind} data-testid={`diff-${r.section}.${r.key}`}>
                  <td className="mono">{r.key || r.section}</td>
                  <td className="old">{r.old}</td>
                  <td className="new">{r.new}</td>
                  <td>{r.relative === null ? r.kind : `${r.relative >= 0 ? "+" : ""}${(r.relative * 100).toFixed(1)} %`}</td>
                </tr>
              </Fragment>
            );
          })}
        </tbody>
      </table>
      <div className="row wrap review">
        <label className="grow">
          Review comment (required)
          <input value={comment} onChange={(e) => setComment(e.target.value)} data-testid="review-comment" placeholder="why" />
        </label>
        <RoleButton action="parameter_set.review" reason={notProposed ?? ownReason} onClick={() => review("approve")} data-testid="approve">
          Approve
        </RoleButton>
        <RoleButton action="parameter_set.review" reason={notProposed ?? ownReason} className="danger" onClick={() => review("reject")} data-testid="reject">
          Reject
        </RoleButton>
        <ErrorNote error={errors.review} testId="review-error" />
      </div>
      <div className="row">
        <span>Export:</span>
        {(["json", "dcm", "cdf"] as const).map((f) => (
          <button key={f} className="ghost" onClick={() => exportAs(f)} data-testid={`export-${f}`}>
            {f.toUpperCase()}
          </button>
        ))}
        <ErrorNote error={errors.export} />
        {canActivate !== null && (
          <RoleButton
            action="parameter_set.review"
            reason={!canActivate ? "this server cannot activate sets (no /activate in its OpenAPI)" : set.status !== "approved" ? "only the approved set can be activated" : null}
            onClick={activate}
            data-testid="activate"
          >
            Activate on the unit
          </RoleButton>
        )}
        <ErrorNote error={errors.activate} />
        {note && <span className="ok" data-testid="set-note">{note}</span>}
      </div>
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
    const l = Number(limp);
    if (!Number.isFinite(l) || l < -0.5 || l > 90) return setErrors({ edit: `limp-home must be within −0.5…90°, got "${limp}"` });
    content = withValue(content, "dead_zone.limp_home_deg", l);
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
            Comment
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

function RunsToPropose({ unitId, onDone }: { unitId: number; onDone(): Promise<void> }) {
  const [runs, setRuns] = useState<Run[]>([]);
  const [errors, setErrors] = useState<Record<number, string | null>>({});
  useEffect(() => {
    must(api.GET("/api/runs", { params: { query: { unit_id: unitId, status: "done" } } })).then(setRuns, () => {});
  }, [unitId]);
  if (!runs.length) return null;
  async function propose(id: number) {
    try {
      await must(api.POST("/api/runs/{run_id}/propose", { params: { path: { run_id: id } }, body: { comment: `from run #${id}` } }));
      setErrors({});
      await onDone();
    } catch (e) {
      setErrors({ [id]: (e as Error).message });
    }
  }
  return (
    <Card title="Finished runs">
      <table className="table compact">
        <tbody>
          {runs.map((r) => (
            <tr key={r.id}>
              <td>#{r.id}</td>
              <td>{r.kind}</td>
              <td>{when(r.finished_at)}</td>
              <td>
                <RoleButton action="parameter_set.propose" onClick={() => propose(r.id)} data-testid={`propose-run-${r.id}`}>
                  Propose from this run
                </RoleButton>
                <ErrorNote error={errors[r.id]} />
              </td>
            </tr>
          ))}
        </tbody>
      </table>
    </Card>
  );
}
