import { chromium } from "playwright-core";
import fs from "node:fs";
const b = await chromium.launch({ executablePath: "/usr/bin/chromium", args: ["--headless","--no-sandbox","--disable-gpu"] });
const p = await b.newPage({ viewport: { width: 1000, height: 700 } });
await p.goto("http://127.0.0.1:8634/");
await p.waitForTimeout(8000);
await b.startTracing(p, { path: "/tmp/trace.json" });
await p.waitForTimeout(4000);
await b.stopTracing();
await p.screenshot({ path: `/tmp/v3d-${process.argv[2]}.png` });
await b.close();
const t = JSON.parse(fs.readFileSync("/tmp/trace.json")).traceEvents;
const agg = {};
for (const e of t) if (e.ph === "X" && e.dur) { const k = e.name; agg[k] = (agg[k] || [0,0]); agg[k][0] += e.dur/1e6; agg[k][1]++; }
const g = (k) => agg[k] ? `${agg[k][0].toFixed(2)} s (${agg[k][1]})` : "0";
console.log(process.argv[2], "4 s idle: frames", g("FireAnimationFrame"), "GPUTask", g("GPUTask"), "RunTask", g("RunTask"));
