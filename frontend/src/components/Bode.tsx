import { useMemo } from "react";
import type { AlignedData, Options } from "uplot";
import { bode, type StateSpace } from "../lib/bode";
import { Plot } from "./Plot";

const logX = { x: { time: false, distr: 3 as const } };

export function BodePlot({ model, title }: { model: StateSpace; title: string }) {
  const { w, magDb, phaseDeg } = useMemo(() => bode(model, 1, Math.PI / model.period_s * 0.9, 300), [model]);
  const mag: Omit<Options, "width" | "height"> = {
    title: `${title} — magnitude [dB]`,
    scales: logX,
    series: [{ label: "ω [rad/s]" }, { label: "|G| [dB]", stroke: "#3b82f6", width: 2 }],
    axes: [{ stroke: "#9aa4b2", grid: { stroke: "#2a3140" } }, { stroke: "#9aa4b2", grid: { stroke: "#2a3140" } }],
    legend: { show: false },
  };
  const ph: Omit<Options, "width" | "height"> = {
    ...mag,
    title: "phase [°]",
    series: [{ label: "ω [rad/s]" }, { label: "∠G [°]", stroke: "#e8a33d", width: 2 }],
  };
  return (
    <div className="grid2">
      <Plot options={mag} data={[w, magDb] as AlignedData} height={180} />
      <Plot options={ph} data={[w, phaseDeg] as AlignedData} height={180} />
    </div>
  );
}
