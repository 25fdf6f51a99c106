import { useEffect, useState } from "react";
import { api, type Run, type Unit } from "../api/client";
import { JobPanel, KeyValues } from "../components/Jobs";
import { Card } from "../components/ui";
import { ConvergencePlot } from "../components/Convergence";
import { formatValue, valueAt } from "../lib/diff";

export const CALIBRATION_KINDS = ["calibration", "startup_calibration", "startup-calibration", "calibrate", "adaptation"];

/** Result sections of a calibration next to the unit's approved values. */
function Beside({ run, unitId }: { run: Run; unitId: number }) {
  const [approved, setApproved] = useState<Record<string, unknown> | null>(null);
  useEffect(() => {
    api.GET("/api/units/{unit_id}/parameter-sets/approved", { params: { path: { unit_id: unitId } } }).then((r) => setApproved(r.data?.content ?? null));
  }, [unitId]);
  const result = run.result ?? {};
  const rows: [string, unknown, unknown][] = [];
  for (const section of ["sensor_calibration", "dead_zone"]) {
    const s = (result as Record<string, unknown>)[section];
    if (s && typeof s === "object") {
      for (const [k, v] of Object.entries(s)) rows.push([`${section}.${k}`, v, valueAt(approved, `${section}.${k}`)]);
    }
  }
  return (
    <>
      <table className="table compact" data-testid="calibration-result">
        <thead><tr><th>Parameter</th><th>This run</th><th>Approved</th></tr></thead>
        <tbody>
          {rows.map(([k, v, a]) => (
            <tr key={k}><td className="mono">{k}</td><td>{formatValue(v)}</td><td className="muted">{formatValue(a)}</td></tr>
          ))}
        </tbody>
      </table>
      <KeyValues data={run.metrics} />
    </>
  );
}

export function CalibratePage({ unit }: { unit: Unit | null }) {
  return (
    <div className="page">
      <JobPanel
        unit={unit}
        title="Start-up calibration"
        kindNames={CALIBRATION_KINDS}
        render={(run) => unit && <Beside run={run} unitId={unit.id} />}
      />
      <Card title="Adaptation (b_l, b_u, dead-zone position)">
        {unit ? <ConvergencePlot unitId={unit.id} /> : <p className="muted">Pick a unit first.</p>}
      </Card>
    </div>
  );
}
