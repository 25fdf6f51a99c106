/**
 * The live view's recorder: Record starts a "recording" job on the connected unit (it saves
 * the unit's telemetry from then on), Stop ends it (the job's cancel, which for this kind
 * keeps the recording); once saved, the run's trace downloads as MDF4 or CSV.
 */
import { useEffect, useRef, useState } from "react";
import { download, rawJson, type Run } from "../api/client";
import { ErrorNote, RoleButton } from "./ui";

/** The calls the recorder makes (injectable for tests). */
export interface RecorderClient {
  start(unitId: number, maxDurationS: number): Promise<Run>;
  stop(runId: number): Promise<Run>;
  get(runId: number): Promise<Run>;
  /** the unit's running jobs (a recording started before the page was opened) */
  running(unitId: number): Promise<Run[]>;
  download(path: string, fallbackName: string): Promise<string>;
}

export const apiRecorderClient: RecorderClient = {
  start: (unitId, maxDurationS) =>
    rawJson<Run>("POST", `/api/units/${unitId}/jobs`, { kind: "recording", inputs: { max_duration_s: maxDurationS } }),
  stop: (runId) => rawJson<Run>("POST", `/api/jobs/${runId}/cancel`),
  get: (runId) => rawJson<Run>("GET", `/api/jobs/${runId}`),
  running: (unitId) => rawJson<Run[]>("GET", `/api/jobs?unit_id=${unitId}&status=running`),
  download,
};

/** The longest recordings offered [s] (the server caps a recording at 600 s). */
export const MAX_DURATIONS_S = [10, 60, 600] as const;
const POLL_MS = 1000;

export function traceUrl(runId: number, format: "mdf4" | "csv"): string {
  return `/api/runs/${runId}/trace?format=${format}`;
}

const active = (run: Run | null) => run !== null && (run.status === "queued" || run.status === "running");

export function Recorder({
  unitId,
  reason,
  client = apiRecorderClient,
}: {
  unitId: number;
  /** why recording is not possible now (not connected, a fault latched), or null */
  reason: string | null;
  client?: RecorderClient;
}) {
  const [run, setRun] = useState<Run | null>(null);
  const [maxS, setMaxS] = useState<number>(60);
  const [busy, setBusy] = useState(false);
  const [error, setError] = useState<string | null>(null);
  const [elapsed, setElapsed] = useState(0);
  const startedAt = useRef(0);

  // an error the condition caused (a latched fault, no connection) goes when the condition does
  useEffect(() => {
    if (reason === null) setError(null);
  }, [reason]);

  // a recording still running from before (a reload, another tab): pick it up to stop it
  useEffect(() => {
    let gone = false;
    client.running(unitId).then(
      (runs) => {
        const rec = runs.find((r) => r.kind === "recording");
        if (!gone && rec) {
          startedAt.current = rec.started_at ? Date.parse(rec.started_at) : Date.now();
          setRun((now) => now ?? rec);
        }
      },
      () => {}, // the Record button still works; its own errors show
    );
    return () => {
      gone = true;
    };
  }, [unitId, client]);

  // while it records: the elapsed time, and a poll that notices it ended by itself (the cap)
  const recording = active(run);
  const runId = run?.id ?? null;
  useEffect(() => {
    if (!recording || runId === null) return;
    const t = setInterval(async () => {
      setElapsed((Date.now() - startedAt.current) / 1000);
      try {
        const now = await client.get(runId);
        if (!active(now)) setRun(now);
      } catch (e) {
        setError((e as Error).message);
      }
    }, POLL_MS);
    return () => clearInterval(t);
  }, [recording, runId, client]);

  async function start() {
    setBusy(true);
    setError(null);
    try {
      const started = await client.start(unitId, maxS);
      startedAt.current = Date.now();
      setElapsed(0);
      setRun(started);
    } catch (e) {
      setError((e as Error).message);
    } finally {
      setBusy(false);
    }
  }

  async function stop() {
    if (!run) return;
    setBusy(true);
    try {
      let now = await client.stop(run.id);
      while (active(now)) {
        await new Promise((r) => setTimeout(r, 200));
        now = await client.get(run.id);
      }
      setRun(now);
    } catch (e) {
      setError((e as Error).message);
    } finally {
      setBusy(false);
    }
  }

  async function fetchTrace(format: "mdf4" | "csv") {
    if (!run) return;
    try {
      await client.download(traceUrl(run.id, format), `run-${run.id}.${format === "mdf4" ? "mf4" : "csv"}`);
    } catch (e) {
      setError((e as Error).message);
    }
  }

  const m = (run?.metrics ?? {}) as Record<string, unknown>;
  const saved = run !== null && run.status === "done" && run.has_trace;
  return (
    <div className="row wrap" data-testid="recorder">
      {recording ? (
        <RoleButton action="run.create" onClick={stop} disabled={busy} data-testid="record-stop">
          ■ Stop
        </RoleButton>
      ) : (
        <RoleButton action="run.create" reason={reason} onClick={start} disabled={busy} data-testid="record-start">
          ● Record
        </RoleButton>
      )}
      <label className="inline" title="the recording stops by itself after this long">
        at most
        <select value={maxS} onChange={(e) => setMaxS(Number(e.target.value))} disabled={recording} data-testid="record-max">
          {MAX_DURATIONS_S.map((s) => <option key={s} value={s}>{s} s</option>)}
        </select>
      </label>
      {recording && (
        <span className="pill bad" data-testid="record-state">
          recording {elapsed.toFixed(0)} s (run #{run?.id})
        </span>
      )}
      {saved && (
        <span data-testid="record-saved">
          run #{run.id}: {String(m.samples ?? "?")} samples, {Number(m.duration_s ?? 0).toFixed(2)} s
          {Number(m.lost ?? 0) > 0 ? `, ${String(m.lost)} lost` : ""} —{" "}
          <a href={traceUrl(run.id, "mdf4")} onClick={(e) => { e.preventDefault(); fetchTrace("mdf4"); }} data-testid="record-mdf4">
            MDF4
          </a>{" "}
          ·{" "}
          <a href={traceUrl(run.id, "csv")} onClick={(e) => { e.preventDefault(); fetchTrace("csv"); }} data-testid="record-csv">
            CSV
          </a>
        </span>
      )}
      {run !== null && !recording && !saved && (
        <span className="muted" data-testid="record-nothing">
          run #{run.id} {run.status}{run.error ? `: ${run.error}` : run.status === "done" ? ": no telemetry arrived while it recorded" : ""}
        </span>
      )}
      <ErrorNote error={error} testId="record-error" />
    </div>
  );
}
