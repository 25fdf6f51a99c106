import type { Run, Unit } from "../api/client";
import { JobPanel, KeyValues } from "../components/Jobs";
import {
  ModelBodeChart,
  ResidualCharts,
  SweepChart,
  ValidationChart,
  type ModelBode,
  type Residuals,
  type SweepPlot,
  type Validation,
} from "../components/ResultPlots";

interface IdentPlots {
  sweep?: SweepPlot;
  models?: Record<string, { bode?: ModelBode; residuals?: Residuals; validation?: Validation }>;
}

function IdentResult({ run }: { run: Run }) {
  const r = (run.result ?? {}) as Record<string, any>;
  const { plots, ...metrics } = (run.metrics ?? {}) as Record<string, any> & { plots?: IdentPlots };
  const models = (r.plant_models ?? {}) as Record<string, any>;
  return (
    <div data-testid="ident-result">
      <h3>Dead-zone</h3>
      <KeyValues data={r.dead_zone} />
      {plots?.sweep && <SweepChart sweep={plots.sweep} />}
      {Object.entries(models).map(([side, m]) => {
        const p = plots?.models?.[side];
        return (
          <div key={side}>
            <h3>
              Model {side}: fit {typeof m.fit_percent === "number" ? `${m.fit_percent.toFixed(1)} %` : "—"}
            </h3>
            <KeyValues data={m.validation} />
            {p?.bode && <ModelBodeChart bode={p.bode} side={side} />}
            {p?.residuals && <ResidualCharts res={p.residuals} side={side} />}
            {p?.validation && <ValidationChart v={p.validation} side={side} />}
            {!p && <p className="muted small">This run has no plot data (it predates them).</p>}
          </div>
        );
      })}
      <details>
        <summary className="muted small">full report</summary>
        <KeyValues data={metrics} />
      </details>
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
