import { useEffect, useRef } from "react";
import uPlot, { type AlignedData, type Options } from "uplot";
import "uplot/dist/uPlot.min.css";
import { legendDefinition } from "../lib/glossary";

/** Each legend entry's definition as its tooltip (an entry the glossary lacks is marked). */
function defineLegend(root: HTMLElement) {
  root.querySelectorAll<HTMLElement>(".u-legend .u-series").forEach((row) => {
    const text = row.querySelector(".u-label")?.textContent ?? "";
    const definition = legendDefinition(text);
    if (definition) row.title = definition;
    else row.dataset.undefined = text;
  });
}

/** A uPlot chart that follows its container's width; `data` updates redraw in place. */
export function Plot({
  options,
  data,
  height = 260,
  aspect,
  testId,
}: {
  options: Omit<Options, "width" | "height">;
  data: AlignedData;
  height?: number;
  /** height as this fraction of the width (for equal-scale x–y plots) instead of `height` */
  aspect?: number;
  testId?: string;
}) {
  const box = useRef<HTMLDivElement>(null);
  const chart = useRef<uPlot | null>(null);
  const optionsKey = JSON.stringify(options, (_k, v) => (typeof v === "function" ? String(v) : v));

  useEffect(() => {
    const el = box.current;
    if (!el) return;
    const size = () => {
      const width = Math.max(200, el.clientWidth);
      return { width, height: aspect ? Math.round(width * aspect) : height };
    };
    const u = new uPlot({ ...options, ...size() } as Options, data, el);
    chart.current = u;
    defineLegend(u.root);
    const ro = new ResizeObserver(() => u.setSize(size()));
    ro.observe(el);
    return () => {
      ro.disconnect();
      u.destroy();
      chart.current = null;
    };
    // eslint-disable-next-line react-hooks/exhaustive-deps
  }, [optionsKey, height, aspect]);

  useEffect(() => {
    chart.current?.setData(data);
  }, [data]);

  return <div ref={box} className="plot" data-testid={testId} />;
}
