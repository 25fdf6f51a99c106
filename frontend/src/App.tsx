import { useCallback, useEffect, useState } from "react";
import { api, must, type Unit } from "./api/client";
import { useAuth } from "./auth";
import { LoginPage } from "./pages/Login";
import { UnitsPage } from "./pages/Units";
import { LivePage } from "./pages/Live";
import { CalibratePage } from "./pages/Calibrate";
import { IdentifyPage } from "./pages/Identify";
import { DesignPage } from "./pages/Design";
import { AnalysisPage } from "./pages/Analysis";
import { ParameterSetsPage } from "./pages/ParameterSets";

const PAGES = [
  ["units", "Units"],
  ["live", "Live"],
  ["calibrate", "Calibrate & adapt"],
  ["identify", "Identify"],
  ["design", "Design & battery"],
  ["analysis", "Analysis"],
  ["sets", "Parameter sets"],
] as const;
type Page = (typeof PAGES)[number][0];

function pageFromHash(): Page {
  const name = window.location.hash.replace(/^#\/?/, "").split("/")[0];
  return (PAGES.find(([p]) => p === name)?.[0] ?? "units") as Page;
}

export interface UnitContext {
  units: Unit[];
  unitId: number | null;
  setUnitId(id: number): void;
  refreshUnits(): Promise<void>;
}

export function App() {
  const { user, ready, logout } = useAuth();
  const [page, setPage] = useState<Page>(pageFromHash);
  const [units, setUnits] = useState<Unit[]>([]);
  const [unitId, setUnitIdState] = useState<number | null>(() => {
    const v = Number(localStorage.getItem("throttlelab.unit"));
    return Number.isInteger(v) && v > 0 ? v : null;
  });

  useEffect(() => {
    const onHash = () => setPage(pageFromHash());
    window.addEventListener("hashchange", onHash);
    return () => window.removeEventListener("hashchange", onHash);
  }, []);

  const setUnitId = useCallback((id: number) => {
    localStorage.setItem("throttlelab.unit", String(id));
    setUnitIdState(id);
  }, []);

  const refreshUnits = useCallback(async () => {
    const list = await must(api.GET("/api/units"));
    setUnits(list);
    setUnitIdState((cur) => (cur !== null && list.some((u) => u.id === cur) ? cur : (list[0]?.id ?? null)));
  }, []);

  useEffect(() => {
    if (user) refreshUnits().catch(() => {});
  }, [user, refreshUnits]);

  if (!ready) return <div className="loading">Loading…</div>;
  if (!user) return <LoginPage />;

  const ctx: UnitContext = { units, unitId, setUnitId, refreshUnits };
  const unit = units.find((u) => u.id === unitId) ?? null;
  return (
    <div className="app">
      <header className="top">
        <span className="brand">ThrottleLab</span>
        <nav>
          {PAGES.map(([p, label]) => (
            <a key={p} href={`#/${p}`} className={p === page ? "active" : ""} data-testid={`nav-${p}`}>
              {label}
            </a>
          ))}
        </nav>
        <label className="unitpick">
          Unit{" "}
          <select
            value={unitId ?? ""}
            onChange={(e) => setUnitId(Number(e.target.value))}
            data-testid="unit-select"
          >
            {units.length === 0 && <option value="">none</option>}
            {units.map((u) => (
              <option key={u.id} value={u.id}>
                {u.serial}
              </option>
            ))}
          </select>
        </label>
        <span className="who" data-testid="whoami">
          {user.name} · <b>{user.role}</b>
        </span>
        <button className="ghost" onClick={logout} data-testid="logout">
          Log out
        </button>
      </header>
      <main>
        {page === "units" && <UnitsPage {...ctx} />}
        {page === "live" && <LivePage unit={unit} />}
        {page === "calibrate" && <CalibratePage unit={unit} />}
        {page === "identify" && <IdentifyPage unit={unit} />}
        {page === "design" && <DesignPage unit={unit} />}
        {page === "analysis" && <AnalysisPage unit={unit} />}
        {page === "sets" && <ParameterSetsPage unit={unit} refreshUnits={refreshUnits} />}
      </main>
    </div>
  );
}
