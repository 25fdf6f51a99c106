// Starts a real ThrottleLab backend for the e2e test: temporary data dir, demo users,
// a free port; reads the demo passwords from its banner.
import { spawn } from "node:child_process";
import { mkdtempSync, rmSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import { join } from "node:path";

export async function freePort() {
  return new Promise((resolve, reject) => {
    const s = createServer();
    s.listen(0, "127.0.0.1", () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
    s.on("error", reject);
  });
}

export async function startBackend({ bin, port, dataDir, viserPort, extraArgs = [] }) {
  dataDir ??= mkdtempSync(join(tmpdir(), "throttlelab-e2e-"));
  port ??= await freePort();
  viserPort ??= await freePort(); // the 3D view's own port (not the default 8080 others may hold)
  const args = ["serve", "--demo", "--data-dir", dataDir, "--port", String(port), "--log-level", "warning", ...extraArgs];
  const env = { ...process.env, PYTHONUNBUFFERED: "1", THROTTLELAB_VISER_PORT: String(viserPort) };
  const proc = spawn(bin, args, { stdio: ["ignore", "pipe", "pipe"], env });
  let out = "";
  proc.stdout.on("data", (d) => (out += d));
  proc.stderr.on("data", (d) => (out += d));
  const url = `http://127.0.0.1:${port}`;
  const deadline = Date.now() + 60000;
  for (;;) {
    if (proc.exitCode !== null) throw new Error(`backend exited (${proc.exitCode}):\n${out}`);
    if (Date.now() > deadline) throw new Error(`backend did not answer /healthz in 60 s:\n${out}`);
    try {
      const r = await fetch(`${url}/healthz`);
      if (r.ok && /demo accounts/.test(out)) break;
    } catch {
      /* not up yet */
    }
    await new Promise((r) => setTimeout(r, 200));
  }
  const users = {};
  for (const m of out.matchAll(/^\s+(admin|engineer|operator)\s+(\S+)\s+(\S+)\s*$/gm)) {
    users[m[1]] = { name: m[2], password: m[3] };
  }
  if (!users.operator || !users.engineer || !users.admin) throw new Error(`no demo credentials in:\n${out}`);
  return {
    url,
    port,
    viserPort,
    dataDir,
    users,
    log: () => out,
    async stop({ keepData = false } = {}) {
      if (proc.exitCode === null) {
        proc.kill("SIGINT");
        await new Promise((r) => {
          const t = setTimeout(() => { proc.kill("SIGKILL"); r(); }, 10000);
          proc.on("exit", () => { clearTimeout(t); r(); });
        });
      }
      if (!keepData) rmSync(dataDir, { recursive: true, force: true });
    },
  };
}

/** A tiny JSON client for seeding through the API. */
export async function apiAs(url, user) {
  const r = await fetch(`${url}/api/auth/login`, {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify({ name: user.name, password: user.password }),
  });
  if (!r.ok) throw new Error(`login ${user.name}: ${r.status} ${await r.text()}`);
  const { access_token } = await r.json();
  return async (method, path, body, headers = {}) => {
    const res = await fetch(`${url}${path}`, {
      method,
      headers: { Authorization: `Bearer ${access_token}`, "Content-Type": "application/json", ...headers },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    const text = await res.text();
    let data;
    try { data = JSON.parse(text); } catch { data = text; }
    return { status: res.status, data, headers: res.headers };
  };
}
