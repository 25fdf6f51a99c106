import { useCallback, useEffect, useState, type FormEvent } from "react";
import { api, must, type UnitStatus } from "../api/client";
import type { UnitContext } from "../App";
import { Card, ErrorNote, RoleButton } from "../components/ui";
import { checkSerial, checkSimAddress } from "../lib/validate";

type Kind = "nominal" | "spread" | "can";

export function UnitsPage({ units, unitId, setUnitId, refreshUnits }: UnitContext) {
  const [status, setStatus] = useState<Record<number, UnitStatus>>({});
  const [rowError, setRowError] = useState<Record<number, string>>({});

  const poll = useCallback(async () => {
    const entries = await Promise.all(
      units.map(async (u) => {
        const r = await api.GET("/api/units/{unit_id}/status", { params: { path: { unit_id: u.id } } });
        return [u.id, r.data] as const;
      }),
    );
    setStatus(Object.fromEntries(entries.filter(([, s]) => s)) as Record<number, UnitStatus>);
  }, [units]);

  useEffect(() => {
    poll().catch(() => {});
    const t = setInterval(() => poll().catch(() => {}), 2000);
    return () => clearInterval(t);
  }, [poll]);

  async function connection(id: number, verb: "connect" | "disconnect") {
    setRowError((e) => ({ ...e, [id]: "" }));
    try {
      const path = verb === "connect" ? "/api/units/{unit_id}/connect" : "/api/units/{unit_id}/disconnect";
      const s = await must(api.POST(path, { params: { path: { unit_id: id } } }));
      setStatus((cur) => ({ ...cur, [id]: s }));
    } catch (e) {
      setRowError((cur) => ({ ...cur, [id]: (e as Error).message }));
    }
  }

  return (
    <div className="page">
      <Card title="Units">
        <table className="table" data-testid="units-table">
          <thead>
            <tr>
              <th>Serial</th>
              <th>Connection</th>
              <th>State</th>
              <th>Mode</th>
              <th>Fault</th>
              <th>Approved set</th>
              <th />
            </tr>
          </thead>
          <tbody>
            {units.length === 0 && (
              <tr>
                <td colSpan={7} className="muted">
                  No units yet — register one below.
                </td>
              </tr>
            )}
            {units.map((u) => {
              const s = status[u.id];
              return (
                <tr key={u.id} className={u.id === unitId ? "selected" : ""} data-testid={`unit-row-${u.serial}`}>
                  <td>
                    <a href="#/live" onClick={() => setUnitId(u.id)}>
                      {u.serial}
                    </a>
                  </td>
                  <td>
                    {u.connection_kind}
                    <span className="muted"> {String(u.connection_settings.address ?? u.connection_settings.channel ?? "")}</span>
                  </td>
                  <td>
                    {!s ? "…" : s.connected ? (s.alive ? <span className="ok">connected</span> : <span className="bad">worker down</span>) : "disconnected"}
                  </td>
                  <td>{s?.mode ?? "—"}</td>
                  <td>{s && s.faults?.length ? <span className="bad">{s.faults.join(", ")}</span> : "none"}</td>
                  <td>{u.approved_version ? `v${u.approved_version}` : <span className="muted">none</span>}</td>
                  <td className="actions">
                    {s?.connected ? (
                      <button className="ghost" onClick={() => connection(u.id, "disconnect")}>
                        Disconnect
                      </button>
                    ) : (
                      <button onClick={() => connection(u.id, "connect")} data-testid={`connect-${u.serial}`}>
                        Connect
                      </button>
                    )}
                    <button className="ghost" onClick={() => { setUnitId(u.id); window.location.hash = "#/live"; }}>
                      Live
                    </button>
                    <ErrorNote error={rowError[u.id]} />
                  </td>
                </tr>
              );
            })}
          </tbody>
        </table>
      </Card>
      <RegisterForm onDone={async (id) => { await refreshUnits(); setUnitId(id); }} />
    </div>
  );
}

function RegisterForm({ onDone }: { onDone(id: number): Promise<void> }) {
  const [serial, setSerial] = useState("");
  const [kind, setKind] = useState<Kind>("nominal");
  const [seed, setSeed] = useState("1");
  const [index, setIndex] = useState("0");
  const [iface, setIface] = useState("socketcan");
  const [channel, setChannel] = useState("can0");
  const [error, setError] = useState<string | null>(null);
  const [busy, setBusy] = useState(false);

  async function submit(e: FormEvent) {
    e.preventDefault();
    const s = checkSerial(serial);
    if (!s.ok) return setError(s.error);
    let body;
    if (kind === "can") {
      if (!iface.trim() || !channel.trim()) return setError("CAN interface and channel are required");
      body = { serial: s.value, type: "etb", connection_kind: "can" as const, connection_settings: { interface: iface.trim(), channel: channel.trim() } };
    } else {
      const addr = checkSimAddress(kind === "nominal" ? "nominal" : `spread:${seed.trim()}:${index.trim()}`);
      if (!addr.ok) return setError(addr.error);
      body = { serial: s.value, connection_kind: "simulated" as const, connection_settings: { address: addr.value } };
    }
    setBusy(true);
    setError(null);
    try {
      const u = await must(api.POST("/api/units", { body }));
      setSerial("");
      await onDone(u.id);
    } catch (err) {
      setError((err as Error).message);
    } finally {
      setBusy(false);
    }
  }

  return (
    <Card title="Register a unit">
      <form className="row wrap" onSubmit={submit} data-testid="register-form">
        <label>
          Serial
          <input value={serial} onChange={(e) => setSerial(e.target.value)} placeholder="ETB-0001" name="serial" />
        </label>
        <label>
          Kind
          <select value={kind} onChange={(e) => setKind(e.target.value as Kind)} name="kind">
            <option value="nominal">simulated, nominal</option>
            <option value="spread">simulated, from the spread</option>
            <option value="can">CAN bus</option>
          </select>
        </label>
        {kind === "spread" && (
          <>
            <label>
              Seed
              <input value={seed} onChange={(e) => setSeed(e.target.value)} size={5} />
            </label>
            <label>
              Index
              <input value={index} onChange={(e) => setIndex(e.target.value)} size={5} />
            </label>
          </>
        )}
        {kind === "can" && (
          <>
            <label>
              Interface
              <input value={iface} onChange={(e) => setIface(e.target.value)} size={10} />
            </label>
            <label>
              Channel
              <input value={channel} onChange={(e) => setChannel(e.target.value)} size={8} />
            </label>
          </>
        )}
        <RoleButton action="unit.register" type="submit" disabled={busy} data-testid="register-submit">
          Register
        </RoleButton>
        <ErrorNote error={error} testId="register-error" />
      </form>
    </Card>
  );
}
