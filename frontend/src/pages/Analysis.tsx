import type { Run, Unit } from "../api/client";
import { JobPanel, KeyValues } from "../components/Jobs";
import { LimitCycleChart, type LimitCycleReport } from "../components/ResultPlots";

function AnalysisResult({ run }: { run: Run }) {
  const m = (run.metrics ?? {}) as Record<string, any>;
  const { nyquist, minus_inverse_n, predicted, simulated, comparison, diagnostics, ...rest } = m;
  return (
    <div>
      {nyquist && minus_inverse_n ? (
        <LimitCycleChart report={{ nyquist, minus_inverse_n, predicted: predicted ?? [], simulated } as LimitCycleReport} />
      ) : (
        <p className="muted">This run has no Nyquist data.</p>
      )}
      <div className="grid2">
        <div>
          <h3>Simulated loop (measured oscillation)</h3>
          <KeyValues data={simulated} />
          <h3>Prediction against simulation</h3>
          <KeyValues data={comparison} />
        </div>
        <div>
          <h3>Case</h3>
          <KeyValues data={rest} />
          <h3>Diagnostics</h3>
          <KeyValues data={diagnostics} />
        </div>
      </div>
    </div>
  );
}

export function AnalysisPage({ unit }: { unit: Unit | null }) {
  return (
    <div className="page">
      <JobPanel
        unit={unit}
        title="Limit-cycle analysis (Nyquist of G with −1/N(A))"
        kindNames={["limit_cycle", "analysis", "limit-cycle", "describing_function"]}
        render={(run) => <AnalysisResult run={run} />}
      />
    </div>
  );
}
