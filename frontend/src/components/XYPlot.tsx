import type uPlot from "uplot";
import type { AlignedData, Options } from "uplot";
import { Plot } from "./Plot";

export interface XYSeries {
  label: string;
  x: number[];
  y: number[];
  stroke: string;
  width?: number;
  dash?: number[];
  /** draw markers only (no line) */
  points?: boolean;
}

/** A polyline through every point in order (for parametric curves), clipped to the plot. */
const polyline: uPlot.Series.PathBuilder = (u, seriesIdx) => {
  const d = u.data[seriesIdx] as unknown as [number[], number[]];
  const s = u.series[seriesIdx];
  const [sx, sy] = [s.facets![0].scale, s.facets![1].scale];
  const path = new Path2D();
  for (let i = 0; i < d[0].length; i++) {
    const px = u.valToPos(d[0][i], sx, true);
    const py = u.valToPos(d[1][i], sy, true);
    if (i === 0) path.moveTo(px, py);
    else path.lineTo(px, py);
  }
  const clip = new Path2D();
  clip.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
  return { stroke: path, clip, flags: 0 };
};

const markers: uPlot.Series.PathBuilder = (u, seriesIdx) => {
  const d = u.data[seriesIdx] as unknown as [number[], number[]];
  const s = u.series[seriesIdx];
  const path = new Path2D();
  for (let i = 0; i < d[0].length; i++) {
    const px = u.valToPos(d[0][i], s.facets![0].scale, true);
    const py = u.valToPos(d[1][i], s.facets![1].scale, true);
    path.moveTo(px + 6, py);
    path.arc(px, py, 6, 0, 2 * Math.PI);
  }
  const clip = new Path2D();
  clip.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
  return { stroke: path, clip, flags: 0 };
};

/** An x–y plot (uPlot mode 2): Nyquist curves, the dead-zone sweep. */
export function XYPlot({
  title,
  series,
  xLabel,
  yLabel,
  xRange,
  yRange,
  height = 280,
  aspect,
  testId,
}: {
  title: string;
  series: XYSeries[];
  xLabel: string;
  yLabel: string;
  xRange?: [number, number];
  yRange?: [number, number];
  height?: number;
  /** height as a fraction of the width (see Plot) */
  aspect?: number;
  testId?: string;
}) {
  const axis = { stroke: "#9aa4b2", grid: { stroke: "#2a3140" } };
  const options: Omit<Options, "width" | "height"> = {
    title,
    mode: 2,
    scales: {
      x: { time: false, auto: !xRange, range: xRange },
      y: { auto: !yRange, range: yRange },
    },
    series: [
      {},
      ...series.map((s) => ({
        label: s.label,
        stroke: s.stroke,
        width: s.width ?? 1.5,
        dash: s.dash,
        facets: [
          { scale: "x", auto: !xRange },
          { scale: "y", auto: !yRange },
        ],
        paths: s.points ? markers : polyline,
        points: { show: false },
      })),
    ] as Options["series"],
    axes: [
      { ...axis, label: xLabel },
      { ...axis, label: yLabel },
    ],
    legend: { live: false },
    cursor: { show: false },
  };
  const data = [null, ...series.map((s) => [s.x, s.y])] as unknown as AlignedData;
  return <Plot options={options} data={data} height={height} aspect={aspect} testId={testId} />;
}
