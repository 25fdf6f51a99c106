import type { Run, Unit } from "../api/client";
import { JobPanel, KeyValues } from "../components/Jobs";
import { BodePlot } from "../components/Bode";

function IdentResult({ run }: { run: Run }) {
  const r = (run.result ?? {}) as Record<string, any>;
  const models = (r.plant_models ?? {}) as Record<string, any>;
  return (
    <div data-testid="ident-result">
      <h3>Dead-zone</h3>
      <KeyValues data={r.dead_zone} />
      {Object.entries(models).map(([side, m]) => (
        <div key={side}>
          <h3>Model {side}: fit {typeof m.fit_percent === "number" ? `${m.fit_percent.toFixed(1)} %` : "—"}</h3>
          <KeyValues data={m.validation} />
          {m.A && <BodePlot model={m} title={`Bode of the ${side} model`} />}
        </div>
      ))}
      <KeyValues data={run.metrics} />
    </div>
  );
}

export function IdentifyPage({ unit }: { unit: Unit | null }) {
  return (
    <div className="page">
      <JobPanel unit={unit} title="Identification" kindNames={["identification", "identify"]} render={(run) => <IdentResult run={run} />} />
    </div>
  );
}
