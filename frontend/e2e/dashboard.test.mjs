// End-to-end: the built dashboard served by a real backend (temporary SQLite, simulated
// unit), driven in Debian's headless chromium through playwright-core.
import assert from "node:assert/strict";
import { mkdirSync, readFileSync, rmSync } from "node:fs";
import { dirname, join } from "node:path";
import { after, before, test } from "node:test";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";
import { apiAs, startBackend } from "./backend.mjs";

const here = dirname(fileURLToPath(import.meta.url));
const BIN = process.env.THROTTLELAB_BIN ?? join(here, "../../.venv/bin/throttlelab");
const ARTIFACTS = process.env.ARTIFACTS ?? join(here, "../../test-artifacts/frontend");
const CHROMIUM = process.env.CHROMIUM ?? "/usr/bin/chromium";
const SERIAL = "E2E-0001";
// the 3D view at rest: viser's client draws on demand plus a heartbeat a second
const IDLE_WINDOW_MS = 4000;
const MAX_IDLE_FRAMES = 12;
// a fresh folder per run: screenshots numbered by an earlier run must not linger
rmSync(ARTIFACTS, { recursive: true, force: true });
mkdirSync(ARTIFACTS, { recursive: true });

let backend;
let browser;
let page;
let shot = 0;

async function screenshot(name) {
  shot += 1;
  await page.waitForTimeout(150);
  await page.screenshot({ path: join(ARTIFACTS, `${String(shot).padStart(2, "0")}-${name}.png`), fullPage: true });
}

async function login(role) {
  if (await page.getByTestId("logout").isVisible().catch(() => false)) await page.getByTestId("logout").click();
  const u = backend.users[role];
  await page.locator("input[name=user]").fill(u.name);
  await page.locator("input[name=password]").fill(u.password);
  await page.getByTestId("login-submit").click();
  await page.getByTestId("whoami").filter({ hasText: role }).waitFor();
}

async function go(name) {
  await page.getByTestId(`nav-${name}`).click();
}

async function readout(name) {
  const t = await page.getByTestId(`readout-${name}`).textContent();
  return Number(t);
}

async function until(what, fn, timeoutMs = 20000) {
  const end = Date.now() + timeoutMs;
  let last;
  while (Date.now() < end) {
    try {
      last = await fn();
      if (last) return last;
    } catch (e) {
      last = e;
    }
    await page.waitForTimeout(200);
  }
  await screenshot(`timeout-${what.replace(/\W+/g, "-")}`);
  throw new Error(`timed out waiting for ${what} (last: ${last})`);
}

before(async () => {
  backend = await startBackend({ bin: BIN });
  browser = await chromium.launch({
    executablePath: CHROMIUM,
    args: [
      "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync",
    ],
  });
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  // counts animation frames in every frame of the page (the 3D view's iframe among them)
  await context.addInitScript(() => {
    window.__animationFrames = 0;
    const request = window.requestAnimationFrame.bind(window);
    window.requestAnimationFrame = (cb) => request((t) => (window.__animationFrames++, cb(t)));
  });
  page = await context.newPage();
  page.on("pageerror", (e) => console.error("page error:", e.message));
  await page.goto(backend.url);
});

after(async () => {
  await browser?.close();
  await backend?.stop();
});

test("dashboard: live loop, a job with progress, propose, review, export, roles", async (t) => {
  await t.test("operator logs in; registering a unit is disabled with the reason", async () => {
    await page.locator("input[name=user]").waitFor();
    await screenshot("login");
    await page.getByTestId("login-submit").click();
    assert.match(await page.getByTestId("login-error").textContent(), /required/);
    await login("operator");
    const gate = page.getByTestId("register-submit").locator("..");
    assert.match(await gate.getAttribute("title"), /needs the engineer role/);
    assert.equal(await page.getByTestId("register-submit").isDisabled(), true);
    await screenshot("units-operator");
  });

  await t.test("admin registers a simulated unit and connects it", async () => {
    await login("admin");
    await page.locator("input[name=serial]").fill("bad serial");
    await page.getByTestId("register-submit").click();
    assert.match(await page.getByTestId("register-error").textContent(), /serial/);
    await page.locator("input[name=serial]").fill(SERIAL);
    await page.getByTestId("register-submit").click();
    await page.getByTestId(`unit-row-${SERIAL}`).waitFor();
    await page.getByTestId(`connect-${SERIAL}`).click();
    await page.getByTestId(`unit-row-${SERIAL}`).getByText("connected", { exact: true }).waitFor({ timeout: 30000 });
    await screenshot("units-registered");
  });

  // An approved baseline (v1) to diff against, seeded through the API.
  const admin = await apiAs(backend.url, backend.users.admin);
  const engineer = await apiAs(backend.url, backend.users.engineer);
  const units = (await admin("GET", "/api/units")).data;
  const unitId = units.find((u) => u.serial === SERIAL).id;
  const baseline = JSON.parse(readFileSync(join(here, "baseline-content.json"), "utf8"));
  const v1 = await admin("POST", `/api/units/${unitId}/parameter-sets`, { content: baseline, comment: "e2e baseline" });
  assert.equal(v1.status, 201, JSON.stringify(v1.data));
  const ok1 = await engineer("POST", `/api/parameter-sets/${v1.data.id}/approve`, { comment: "baseline" }, { "If-Match": v1.data.etag });
  assert.equal(ok1.status, 200, JSON.stringify(ok1.data));

  await t.test("operator closes the loop, steps, and sees reference and angle follow", async () => {
    await login("operator");
    await page.getByTestId("unit-select").selectOption({ label: SERIAL });
    await go("live");
    await until("telemetry", async () => (await page.getByTestId("ws-state").textContent()) === "live", 30000);
    // The 3D view renders in software here (no GPU) and would take the CPU the real-time loop
    // needs on this 2-core machine: hidden while stepping, shown for its screenshot.
    await page.getByTestId("view3d-toggle").click();
    await page.getByTestId("view3d-hidden").waitFor();
    // The loop is real-time on a shared 2-core machine: when it latches an overrun fault the
    // operator resets it from the banner and goes again (up to three times).
    const closedLoopStep = async (angle, click) => {
      for (let attempt = 1; ; attempt++) {
        if (await page.getByTestId("fault-banner").isVisible()) {
          await page.getByTestId("reset-fault").click();
          await page.getByTestId("fault-banner").waitFor({ state: "hidden" });
        }
        try {
          // an overrun can latch between the banner check and this click: then the mode
          // change is refused (409) and the banner is back, which the catch below resets
          await page.getByTestId("mode-closed_loop").click();
          await until("closed loop", async () => /closed loop/.test(await page.getByTestId("mode-now").textContent()), 10000);
          await click();
          await until(`reference ${angle}°`, async () => Math.abs((await readout("reference_deg")) - angle) < 1e-6, 5000);
          await until(`angle near ${angle}°`, async () => Math.abs((await readout("sensor1_deg")) - angle) < 1.5, 5000);
          return;
        } catch (e) {
          if (attempt >= 3 || !(await page.getByTestId("fault-banner").isVisible())) throw e;
          console.log(`attempt ${attempt}: fault latched (${await page.getByTestId("fault-banner").textContent()}); resetting`);
        }
      }
    };
    await page.getByTestId("reference-input").fill("95");
    await page.getByTestId("reference-go").click();
    assert.match(await page.getByTestId("reference-error").textContent(), /-0.5…90/);
    await closedLoopStep(30, async () => {
      await page.getByTestId("reference-input").fill("30");
      await page.getByTestId("reference-go").click();
    });
    await page.waitForTimeout(600);
    await screenshot("live-30deg");
    await closedLoopStep(60, async () => {
      await page.getByTestId("reference-input").fill("30");
      await page.getByTestId("reference-go").click();
      await page.waitForTimeout(300);
      await page.getByTestId("step-large").click(); // 30 → 60
    });
    await page.waitForTimeout(1200);
    // the viser 3D view, embedded from its own port on the same host
    await page.getByTestId("view3d-toggle").click();
    const frame = page.getByTestId("view3d");
    await frame.waitFor({ timeout: 15000 });
    const src = await frame.getAttribute("src");
    assert.equal(src, `http://127.0.0.1:${backend.viserPort}/`);
    assert.equal((await fetch(src)).status, 200);
    // the viewer (a WebGL canvas) loads inside the frame and gets its scene over its websocket
    await page.frameLocator("[data-testid=view3d]").locator("canvas").first().waitFor({ timeout: 30000 });
    await frame.scrollIntoViewIfNeeded(); // chromium does not paint an off-screen frame's WebGL
    await page.waitForTimeout(2000);
    // the plate holds 60°: nothing new to draw, so the view draws only viser's 1 s heartbeat
    // (a continuous loop would draw every animation frame, tens a second)
    const viewer = page.frames().find((f) => f.url().startsWith(src));
    assert.ok(viewer, "the 3D view's frame");
    const frames = () => viewer.evaluate(() => window.__animationFrames);
    // a host stall that latches a fault in the window turns the motor off and the plate
    // falls to limp-home: a change the view rightly draws. Then the plate rests there
    // and the window is measured again.
    for (let attempt = 1; ; attempt++) {
      const before = await frames();
      await page.waitForTimeout(IDLE_WINDOW_MS);
      const idleFrames = (await frames()) - before;
      console.log(`3D view at rest: ${idleFrames} animation frames in ${IDLE_WINDOW_MS / 1000} s`);
      if (idleFrames <= MAX_IDLE_FRAMES) break;
      const faulted = await page.getByTestId("fault-banner").isVisible();
      assert.ok(faulted && attempt < 3, `the 3D view drew ${idleFrames} frames at rest`);
    }
    await page.evaluate(() => window.scrollTo(0, 0)); // the full-page shot from the top
    const p99 = await page.getByTestId("lateness-p99").textContent();
    assert.match(p99, /ms/);
    await screenshot("live-step-60deg");
    await page.getByTestId("mode-off").click();
    await page.getByTestId("view3d-toggle").click(); // hidden again for the jobs that follow
  });

  await t.test("operator runs a job and watches its progress reach 100 %", async () => {
    await go("calibrate");
    await page.locator("[data-testid=not-available], [data-testid=job-start]").first().waitFor();
    const calibration = (await page.getByTestId("not-available").count()) === 0;
    await screenshot("calibrate");
    if (!calibration) {
      // No calibration job on this server yet: the battery is the long job with progress.
      await go("design");
      await page.getByText("Step battery").waitFor();
      const panel = page.locator(".card", { has: page.locator("h2", { hasText: "Step battery" }) });
      await panel.locator("label.inline", { hasText: "through" }).locator("input").check();
      await panel.getByTestId("job-start").click();
    } else {
      await page.getByTestId("job-start").first().click(); // the calibration (adaptation below)
    }
    const panel = page.locator(".card", { has: page.getByTestId("job") }).first();
    const seen = new Set();
    await until("the job to finish", async () => {
      seen.add(await panel.getByRole("progressbar").getAttribute("aria-valuenow"));
      const s = await panel.getByTestId("job-status").textContent();
      if (s === "failed") throw new Error(await panel.textContent());
      return s === "done";
    }, 120000);
    assert.equal(await panel.getByRole("progressbar").getAttribute("aria-valuenow"), "100");
    const canPropose = panel.getByTestId("job-propose");
    if (await canPropose.count()) assert.equal(await canPropose.isDisabled(), true); // operator
    if (!calibration) {
      await panel.getByTestId("battery-table").waitFor();
      await page.getByTestId("envelope-plot").first().waitFor();
    }
    await page.waitForTimeout(500);
    await screenshot(calibration ? "calibrate-done" : "battery-done");
    console.log(`progress values seen: ${[...seen].join(", ")}`);
  });

  await t.test("identification, design and limit-cycle results are drawn", async () => {
    // seeded through the API (the operator's page shows the unit's latest run of each kind)
    const job = async (kind, inputs) => {
      const r = await admin("POST", `/api/units/${unitId}/jobs`, { kind, inputs });
      assert.equal(r.status, 202, JSON.stringify(r.data));
      for (const end = Date.now() + 180000; Date.now() < end; ) {
        const j = (await admin("GET", `/api/jobs/${r.data.id}`)).data;
        if (!["queued", "running"].includes(j.status)) {
          assert.equal(j.status, "done", JSON.stringify(j.error));
          return j;
        }
        await new Promise((res) => setTimeout(res, 300));
      }
      throw new Error(`${kind} job did not finish`);
    };
    const ident = await job("identification", { prbs_samples: 6000 });
    await job("design", { identification_run_id: ident.id });
    await job("limit_cycle", {});
    await go("identify");
    await page.getByTestId("sweep-plot").waitFor();
    await page.getByTestId("bode-above").waitFor();
    await page.getByTestId("residuals-below").waitFor();
    await page.getByTestId("validation-above").waitFor();
    await page.waitForTimeout(400);
    await screenshot("identify");
    await go("design");
    await page.getByTestId("nyquist-above").waitFor();
    await page.getByTestId("loop-below").waitFor();
    await page.waitForTimeout(400);
    await screenshot("design");

    // the weight editor: a bad weight is refused next to its field, nothing is sent
    const designCard = page.locator(".card", { has: page.locator("h2", { hasText: "Controller design" }) });
    await page.getByTestId("weight-editor").waitFor();
    assert.match(await page.getByTestId("weights-preset").inputValue(), /^run:\d+$/); // prefilled from the shown design
    const q2 = page.getByTestId("weight-above-controller-Q2");
    const q2Before = await q2.inputValue();
    assert.ok(Number(q2Before) > 0, `Q2 prefilled: "${q2Before}"`);
    const polesBefore = await page.getByTestId("poles-above").textContent();
    const observerBefore = await page.getByTestId("observer-poles-above").textContent();
    const firstRun = await designCard.locator("[data-testid=job] span").first().textContent();
    await page.getByTestId("weight-below-observer-R2").fill("0");
    await designCard.getByTestId("job-start").click();
    await page.getByTestId("weight-below-observer-R2-error").filter({ hasText: "R2 must be > 0" }).waitFor();
    await page.getByTestId("weights-below").screenshot({ path: join(ARTIFACTS, "design-weight-invalid.png") });
    assert.equal(await designCard.locator("[data-testid=job] span").first().textContent(), firstRun, "an invalid form started a job");
    // the preset restores it; then one weight edited: Q2 above divided by 5
    await page.getByTestId("weights-preset").selectOption({ label: "preset: thesis" });
    assert.equal(await page.getByTestId("weight-below-observer-R2-error").count(), 0);
    await q2.fill(String(Number(q2Before) / 5));
    await designCard.getByTestId("job-start").click();
    await until("the new design", async () => {
      const s = await designCard.getByTestId("job-status").textContent();
      if (s === "failed") throw new Error(await designCard.textContent());
      const head = await designCard.locator("[data-testid=job] span").first().textContent();
      return s === "done" && head !== firstRun && (await page.getByTestId("compare-above").count()) > 0;
    }, 60000);
    await page.getByTestId("compare-above").filter({ hasText: "previous #" }).waitFor();
    const polesAfter = await page.getByTestId("poles-above").textContent();
    assert.notEqual(polesAfter, polesBefore, "the closed-loop poles above did not change");
    // the controller weight moved only the controller's poles; the observer's stay
    assert.equal(await page.getByTestId("observer-poles-above").textContent(), observerBefore);
    assert.match(await page.getByTestId("weights-changed-above").textContent(), new RegExp(`Q2 ${q2Before} → ${Number(q2Before) / 5}`));
    console.log(`design: Q2 above ${q2Before} → ${Number(q2Before) / 5}; poles above ${polesBefore} → ${polesAfter}`);
    await page.getByTestId("nyquist-above").waitFor();
    await page.waitForTimeout(500);
    await screenshot("design-weights-edited");
    await go("analysis");
    await page.getByTestId("nyquist-limit-cycle").waitFor();
    assert.ok((await page.getByTestId("predicted-cycles").locator("tbody tr").count()) >= 1);
    await page.waitForTimeout(400);
    await screenshot("analysis");
  });

  await t.test("admin proposes an edited set", async () => {
    await login("admin");
    await go("sets");
    await page.getByTestId("propose-form").waitFor();
    await page.getByTestId("edit-dead_zone.b_u_v").fill("-1");
    await page.getByTestId("propose").click();
    assert.match(await page.getByTestId("propose-error").textContent(), /b_u/);
    await page.getByTestId("edit-dead_zone.b_u_v").fill("1.1");
    await page.getByTestId("propose-comment").fill("b_u from the bench");
    await page.getByTestId("propose").click();
    await page.getByTestId("propose-note").filter({ hasText: "proposed v2" }).waitFor();
    // its own proposal: review disabled with the reason
    await page.getByTestId("set-row-v2").click();
    assert.match(await page.getByTestId("approve-why").textContent(), /proposed version 2; another engineer must review it/);
    await screenshot("sets-admin-proposed");
  });

  await t.test("engineer sees the diff, approves with a comment, exports DCM", async () => {
    await login("engineer");
    await go("sets");
    await page.getByTestId("set-row-v2").click();
    const row = page.getByTestId("diff-dead_zone.b_u_v");
    await row.waitFor();
    assert.match(await row.textContent(), /1\.05.*1\.1/);
    await page.getByTestId("approve").click();
    assert.match(await page.getByTestId("review-error").textContent(), /comment is required/);
    await screenshot("sets-engineer-diff");
    await page.getByTestId("review-comment").fill("bench data checked");
    await page.getByTestId("approve").click();
    await page.getByTestId("set-note").filter({ hasText: "v2 approved" }).waitFor();
    const [download] = await Promise.all([page.waitForEvent("download"), page.getByTestId("export-dcm").click()]);
    const file = join(ARTIFACTS, download.suggestedFilename());
    await download.saveAs(file);
    const dcm = readFileSync(file, "utf8");
    assert.match(dcm, /KONSERVIERUNG_FORMAT|FESTWERT/);
    assert.match(dcm, /1\.1/);
    await screenshot("sets-engineer-approved");
  });

  await t.test("operator cannot approve (disabled with the reason; the API says 403)", async () => {
    const operator = await apiAs(backend.url, backend.users.operator);
    const v3 = await admin("POST", `/api/units/${unitId}/parameter-sets`, { content: baseline, comment: "revert" });
    assert.equal(v3.status, 201);
    await login("operator");
    await go("sets");
    await page.getByTestId("set-row-v3").click();
    await page.getByTestId("approve").waitFor();
    assert.equal(await page.getByTestId("approve").isDisabled(), true);
    assert.match(await page.getByTestId("approve").locator("..").getAttribute("title"), /needs the engineer role/);
    const r = await operator("POST", `/api/parameter-sets/${v3.data.id}/approve`, { comment: "x" }, { "If-Match": v3.data.etag });
    assert.equal(r.status, 403);
    await screenshot("sets-operator");
  });

  await t.test("the live view survives a backend restart: reconnects and shows the gap", async () => {
    await go("live");
    await until("telemetry", async () => (await page.getByTestId("ws-state").textContent()) === "live", 30000);
    await page.waitForTimeout(1000);
    const { port, dataDir } = backend;
    await backend.stop({ keepData: true });
    await until("reconnecting", async () => /reconnecting/.test(await page.getByTestId("ws-state").textContent()));
    await page.waitForTimeout(1500);
    backend = await startBackend({ bin: BIN, port, dataDir, viserPort: backend.viserPort });
    const admin2 = await apiAs(backend.url, backend.users.admin);
    assert.equal((await admin2("POST", `/api/units/${unitId}/connect`)).status, 200);
    await until("live again", async () => (await page.getByTestId("ws-state").textContent()) === "live", 30000);
    await page.waitForTimeout(1500);
    assert.match(await page.getByTestId("readouts").textContent(), /[1-9]\d* gaps? shown/);
    await screenshot("live-after-restart");
  });
});

test("tablet: every page is usable at 1024×768 and 768×1024 with touch", async () => {
  const pages = ["units", "live", "calibrate", "identify", "design", "analysis", "sets"];
  for (const [w, h] of [[1024, 768], [768, 1024]]) {
    const ctx = await browser.newContext({ viewport: { width: w, height: h }, hasTouch: true, isMobile: true, deviceScaleFactor: 1 });
    const tab = await ctx.newPage();
    tab.on("pageerror", (e) => console.error("page error (tablet):", e.message));
    await tab.goto(backend.url);
    const u = backend.users.engineer;
    await tab.locator("input[name=user]").fill(u.name);
    await tab.locator("input[name=password]").fill(u.password);
    await tab.getByTestId("login-submit").tap();
    await tab.getByTestId("whoami").filter({ hasText: "engineer" }).waitFor();
    await tab.getByTestId("unit-select").selectOption({ label: SERIAL });
    for (const name of pages) {
      await tab.getByTestId(`nav-${name}`).tap();
      if (name === "live") {
        await tab.frameLocator("[data-testid=view3d]").locator("canvas").first().waitFor({ timeout: 30000 });
        await tab.getByTestId("view3d").scrollIntoViewIfNeeded();
        await tab.waitForTimeout(2000);
        await tab.evaluate(() => window.scrollTo(0, 0));
      } else await tab.waitForTimeout(900);
      // nothing wider than the screen: no sideways scrolling of the whole page
      const overflow = await tab.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
      assert.ok(overflow <= 1, `${name} at ${w}×${h} is ${overflow}px wider than the screen`);
      // controls big enough to tap (at least 32 px tall)
      const small = await tab.evaluate(() =>
        [...document.querySelectorAll("main button, main select, main input:not([type=checkbox]):not([type=radio])")]
          .filter((el) => el.offsetParent !== null && el.getBoundingClientRect().height < 31.5)
          .map((el) => el.outerHTML.slice(0, 80)),
      );
      assert.deepEqual(small, [], `${name} at ${w}×${h}: controls under 32 px tall`);
      shot += 1;
      await tab.screenshot({ path: join(ARTIFACTS, `${String(shot).padStart(2, "0")}-tablet-${w}x${h}-${name}.png`), fullPage: true });
    }
    await ctx.close();
  }
});
