import type { Unit } from "../api/client";
import { JobPanel, KeyValues } from "../components/Jobs";

export function AnalysisPage({ unit }: { unit: Unit | null }) {
  return (
    <div className="page">
      <JobPanel
        unit={unit}
        title="Limit-cycle analysis (Nyquist of G with −1/N(A))"
        kindNames={["analysis", "limit_cycle", "limit-cycle", "describing_function"]}
        render={(run) => <KeyValues data={run.result ?? run.metrics} />}
      />
    </div>
  );
}
