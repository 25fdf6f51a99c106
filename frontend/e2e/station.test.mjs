// End-to-end: the station workflow in the browser, at 1440×900. An engineer calibrates a
// unit and merges the run into its working draft, runs the dead-zone adaptation from the
// calibrated values (it converges on its plot) and merges it too, scores the draft with
// the step battery and proposes the battery run (a run, not an edited form); the
// proposer's Approve is refused with the reason on the page; a second engineer reads the
// evidence and the diff and approves; the set is activated and closed-loop steps follow;
// a set whose battery fails needs an override with a reason.
// Screenshots of each page at 1440×900 and 1024×768 go to ARTIFACTS/station.
import assert from "node:assert/strict";
import { mkdirSync, rmSync } from "node:fs";
import { readFile } from "node:fs/promises";
import { dirname, join } from "node:path";
import { after, before, test } from "node:test";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";
import { apiAs, startBackend } from "./backend.mjs";

const here = dirname(fileURLToPath(import.meta.url));
const BIN = process.env.THROTTLELAB_BIN ?? join(here, "../../.venv/bin/throttlelab");
const ARTIFACTS = join(process.env.ARTIFACTS ?? join(here, "../../test-artifacts/frontend"), "station");
const CHROMIUM = process.env.CHROMIUM ?? "/usr/bin/chromium";
const SERIAL = "STN-0001";
const REVIEWER = { name: "rita", password: "reviewer-station-pass" };
rmSync(ARTIFACTS, { recursive: true, force: true });
mkdirSync(ARTIFACTS, { recursive: true });

let backend;
let browser;
let page;
let shot = 0;

async function screenshot(name, p = page) {
  shot += 1;
  await p.waitForTimeout(150);
  await p.screenshot({ path: join(ARTIFACTS, `${String(shot).padStart(2, "0")}-${name}.png`), fullPage: true });
}

async function loginAs(name, password, role) {
  if (await page.getByTestId("logout").isVisible().catch(() => false)) await page.getByTestId("logout").click();
  await page.locator("input[name=user]").fill(name);
  await page.locator("input[name=password]").fill(password);
  await page.getByTestId("login-submit").click();
  await page.getByTestId("whoami").filter({ hasText: role }).waitFor();
  await page.getByTestId("unit-select").selectOption({ label: SERIAL }).catch(() => {});
}
const login = (role) => loginAs(backend.users[role].name, backend.users[role].password, role);

async function go(name) {
  await page.getByTestId(`nav-${name}`).click();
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
    await page.waitForTimeout(250);
  }
  await screenshot(`timeout-${what.replace(/\W+/g, "-")}`);
  throw new Error(`timed out waiting for ${what} (last: ${last})`);
}

/** Start the job of the card titled `title`, wait until it is done; the card's locator. */
async function runJob(title, fill = async () => {}, timeoutMs = 180000) {
  const card = page.locator(".card", { has: page.locator("h2", { hasText: title }) });
  await card.getByTestId("job-start").waitFor();
  await fill(card);
  const before = await card.locator("[data-testid=job] span").first().textContent().catch(() => "");
  await card.getByTestId("job-start").click();
  await until(`${title} done`, async () => {
    const head = await card.locator("[data-testid=job] span").first().textContent().catch(() => "");
    const s = await card.getByTestId("job-status").textContent().catch(() => "");
    if (head !== before && s === "failed") throw new Error(await card.textContent());
    return head !== before && s === "done";
  }, timeoutMs);
  return card;
}

before(async () => {
  // E2E_PORT / E2E_VISER_PORT pin the ports on a shared machine (else any free ones)
  const pinned = (name) => (process.env[name] ? Number(process.env[name]) : undefined);
  backend = await startBackend({ bin: BIN, port: pinned("E2E_PORT"), viserPort: pinned("E2E_VISER_PORT") });
  browser = await chromium.launch({
    executablePath: CHROMIUM,
    args: [
      "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync",
    ],
  });
  const context = await browser.newContext({ viewport: { width: 1440, height: 900 }, acceptDownloads: true });
  page = await context.newPage();
  page.on("pageerror", (e) => console.error("page error:", e.message));
  await page.goto(backend.url);
});

after(async () => {
  await browser?.close();
  await backend?.stop();
});

test("station workflow: commission, propose from a run, second-engineer review, activate", async (t) => {
  const admin = await apiAs(backend.url, backend.users.admin);
  const made = await admin("POST", "/api/users", { name: REVIEWER.name, role: "engineer", password: REVIEWER.password });
  assert.equal(made.status, 201, JSON.stringify(made.data));
  let unitId;
  let proposedVersion;

  await t.test("engineer registers and connects the unit", async () => {
    await page.locator("input[name=user]").waitFor();
    await login("engineer");
    await page.locator("input[name=serial]").fill(SERIAL);
    await page.getByTestId("register-submit").click();
    await page.getByTestId(`unit-row-${SERIAL}`).waitFor();
    await page.getByTestId(`connect-${SERIAL}`).click();
    await page.getByTestId(`unit-row-${SERIAL}`).getByText("connected", { exact: true }).waitFor({ timeout: 60000 });
    await page.getByTestId("unit-select").selectOption({ label: SERIAL });
    unitId = (await admin("GET", "/api/units")).data.find((u) => u.serial === SERIAL).id;
    await screenshot("units");
  });

  await t.test("calibration run merges into the working draft over the data sheet", async () => {
    await go("calibrate");
    const card = await runJob("Start-up calibration");
    await card.getByTestId("calibration-result").waitFor();
    await card.getByTestId("job-add-draft").click();
    await card.getByTestId("job-proposed").filter({ hasText: "merged into the working draft v1" }).waitFor();
    await screenshot("calibrate-merged");
    await go("sets");
    const draft = page.getByTestId("working-draft");
    await draft.waitFor();
    // what the calibration did not measure stays at the data sheet's value, and says so
    assert.match(await draft.textContent(), /Not measured yet.*overlap band/s);
    await screenshot("sets-working-draft");
  });

  await t.test("an adaptation run from the calibrated values converges on its plot; it joins the draft", async () => {
    const drafted = (await admin("GET", `/api/units/${unitId}/working-draft`)).data;
    const dz = drafted.content.dead_zone;
    await go("calibrate");
    const card = await runJob("Dead-zone adaptation", async (c) => {
      await c.getByTestId("input-duration_s").fill("10");
      await c.getByTestId("input-initial_b_u_v").fill(String(dz.b_u_v).replace(".", ",")); // a decimal comma is a decimal
      await c.getByTestId("input-initial_b_l_v").fill(String(dz.b_l_v));
      await c.getByTestId("input-initial_dzpos_deg").fill(String(dz.limp_home_deg));
    });
    await card.getByTestId("adaptation-plot").waitFor();
    const text = await card.getByTestId("adaptation-final").textContent();
    assert.match(text, /settled after [\d.]+ s/);
    assert.match(text, /simulator truth/);
    await screenshot("calibrate-adaptation");
    await card.getByTestId("job-add-draft").click();
    await card.getByTestId("job-proposed").filter({ hasText: `merged into the working draft v${drafted.version}` }).waitFor();
  });

  await t.test("the battery scores the draft; the engineer proposes that run with a comment", async () => {
    const drafted = (await admin("GET", `/api/units/${unitId}/working-draft`)).data;
    await go("design");
    const card = await runJob("Step battery", async (c) => {
      await c.getByTestId("input-seed").fill("abc"); // refused at the field, never sent as NaN
      await c.getByTestId("input-error-seed").filter({ hasText: "must be a number" }).waitFor();
      await c.getByTestId("input-seed").fill("");
      await c.getByTestId("input-parameter_set_id").selectOption(String(drafted.id)); // a picker
    });
    await card.getByTestId("battery-table").waitFor();
    await card.getByTestId("job-propose").click();
    assert.match(await card.getByTestId("propose-run-error").textContent(), /needs a comment/);
    await card.getByTestId("job-propose-comment").fill("commissioned: calibration, adaptation, battery on the draft");
    await card.getByTestId("job-propose").click();
    const note = await card.getByTestId("job-proposed").filter({ hasText: "proposed as v" }).textContent();
    proposedVersion = Number(/proposed as v(\d+)/.exec(note)[1]);
    assert.equal(proposedVersion, drafted.version);
    await screenshot("design-battery-proposed");
  });

  await t.test("the proposer's Approve is refused with the reason written next to it", async () => {
    await go("sets");
    await page.getByTestId(`set-row-v${proposedVersion}`).click();
    await page.getByTestId("evidence-summary").waitFor();
    assert.equal(await page.getByTestId("approve").isDisabled(), true);
    assert.match(await page.getByTestId("approve-why").textContent(), /proposed version \d+; another engineer must review it/);
    await screenshot("sets-proposer-refused");
  });

  await t.test("a second engineer reads the evidence and the diff and approves", async () => {
    await loginAs(REVIEWER.name, REVIEWER.password, "engineer");
    await go("sets");
    await page.getByTestId(`set-row-v${proposedVersion}`).click();
    const battery = await page.getByTestId("evidence-battery").textContent();
    assert.match(battery, /16\/16/);
    const origins = await page.getByTestId("origin-sensor_calibration").textContent();
    assert.match(origins, /\(calibration\)/);
    assert.match(await page.getByTestId("origin-dead_zone").textContent(), /data sheet \(not measured\)/);
    await page.getByTestId("diff-table").waitFor();
    assert.match(await page.getByTestId("diff-tolerance").textContent(), /parameter change/);
    await screenshot("sets-review");
    await page.getByTestId("review-comment").fill("battery 16/16, calibration plausible");
    await page.getByTestId("approve").click();
    await page.getByTestId("set-note").filter({ hasText: `v${proposedVersion} approved` }).waitFor();
    await page.getByTestId("activate").click();
    await page.getByTestId("set-note").filter({ hasText: "active on the unit" }).waitFor({ timeout: 30000 });
    await screenshot("sets-approved-activated");
  });

  // A shared machine can stall the loop for a few milliseconds (hypervisor steal); the
  // unit then latches a fault with its motor off, and the engineer resets and steps again,
  // as here, once.
  await t.test("closed-loop steps follow on the activated set", async () => {
    await go("live");
    await until("telemetry", async () => (await page.getByTestId("ws-state").textContent()) === "live", 30000);
    await page.getByTestId("view3d-toggle").click(); // software WebGL here: off while stepping
    const readout = async (name) => Number(await page.getByTestId(`readout-${name}`).textContent());
    const step = async (deg) => {
      await page.getByTestId("mode-closed_loop").click();
      await page.getByTestId("reference-input").fill(String(deg));
      await page.getByTestId("reference-go").click();
      await until(`angle near ${deg}°`, async () => Math.abs((await readout("sensor1_deg")) - deg) < 1.5, 8000);
    };
    try {
      try {
        await step(30);
      } catch (err) {
        if (!(await page.getByTestId("fault-banner").isVisible())) throw err;
        console.log(`step stopped by a fault: ${await page.getByTestId("fault-banner").textContent()}`);
        await page.getByTestId("reset-fault").click();
        await page.getByTestId("fault-banner").waitFor({ state: "hidden" });
        await step(30);
      }
      await step(14);
    } finally {
      await page.waitForTimeout(800);
      await screenshot("live-step-activated");
    }
  });

  await t.test("the recorder records a step job that runs beside it; its trace downloads as MDF4 and CSV", async () => {
    const engineer = await apiAs(backend.url, backend.users.engineer);
    if (await page.getByTestId("fault-banner").isVisible()) { // left by a stall in the steps above
      await page.getByTestId("reset-fault").click();
      await page.getByTestId("fault-banner").waitFor({ state: "hidden" });
    }
    await page.getByTestId("record-start").click();
    await page.getByTestId("record-state").waitFor();
    // the recording holds no job slot: a step job starts on the same unit while it records
    const stepJob = async () => {
      const started = await engineer("POST", `/api/units/${unitId}/jobs`, { kind: "step", inputs: { from_deg: 20, to_deg: 30 } });
      assert.equal(started.status, 202, JSON.stringify(started.data));
      let job = started.data;
      await until("the step job to finish", async () => {
        job = (await engineer("GET", `/api/jobs/${job.id}`)).data;
        return !["queued", "running"].includes(job.status);
      }, 30000);
      return job;
    };
    let job = await stepJob();
    // a stall on this shared machine (hypervisor steal) stops the step with a fault: reset, retry
    for (let attempt = 2; attempt <= 4 && job.status !== "done" && /fault/.test(job.error ?? ""); attempt++) {
      console.log(`step job stopped by a fault: ${job.error}; attempt ${attempt}`);
      await engineer("POST", `/api/units/${unitId}/reset-fault`);
      job = await stepJob();
    }
    assert.equal(job.status, "done", job.error ?? "");
    await screenshot("live-recording-beside-step");
    await page.getByTestId("record-stop").click();
    await page.getByTestId("record-mdf4").waitFor({ timeout: 20000 });
    await page.getByTestId("record-csv").waitFor();
    const saved = await page.getByTestId("record-saved").textContent();
    const samples = Number(/(\d+) samples/.exec(saved)?.[1]);
    assert.ok(samples > 1000, saved); // the step's 1 s at least, of a 1 ms loop
    const [csv] = await Promise.all([page.waitForEvent("download"), page.getByTestId("record-csv").click()]);
    const lines = (await readFile(await csv.path(), "utf8")).trim().split("\n");
    assert.equal(lines.length, samples + 1); // the header and every sample
    const col = lines[0].split(",").indexOf("reference_deg");
    const ref = lines.slice(1).map((l) => Number(l.split(",")[col]));
    const first20 = ref.indexOf(20);
    const last30 = ref.lastIndexOf(30);
    assert.ok(first20 >= 0 && last30 > first20, "the recording holds the step's 20° settle, then its 30° window");
    assert.ok(ref.filter((r) => r === 30).length >= 390, "the step's whole 400 ms window at 30°");
    await screenshot("live-recorded");
  });

  await t.test("a latched fault says what, when, why and what to do; its errors clear on reset", async () => {
    if (!(await page.getByTestId("fault-banner").isVisible())) {
      // no stall so far: make one, as a busy machine would (the worker stopped for 50 ms)
      const { pid } = (await admin("GET", `/api/units/${unitId}/status`)).data;
      process.kill(pid, "SIGSTOP");
      await new Promise((r) => setTimeout(r, 50));
      process.kill(pid, "SIGCONT");
      await page.getByTestId("fault-banner").waitFor({ timeout: 10000 });
      await until("the stall's cause", async () => page.getByTestId("fault-stall").isVisible(), 10000);
    }
    const banner = await page.getByTestId("fault-banner").textContent();
    assert.match(banner, /What to do:/);
    assert.match(await page.getByTestId("fault-stall").textContent(), /ms late, \w+/); // the stall's cause
    assert.match(await page.getByTestId("fault-when").textContent(), /^at \d{1,2}:\d\d:\d\d/); // when it latched
    await page.getByTestId("mode-closed_loop").click(); // refused while latched: a 409 at the control
    await page.locator(".error", { hasText: "fault latched" }).first().waitFor();
    await screenshot("live-fault-explained");
    await page.getByTestId("reset-fault").click();
    await page.getByTestId("fault-banner").waitFor({ state: "hidden" });
    await until("the stale error to clear", async () => (await page.locator(".error", { hasText: "fault latched" }).count()) === 0, 5000);
    await page.getByTestId("mode-off").click();
  });

  await t.test("a set whose battery fails needs an override with a reason", async () => {
    await login("engineer");
    await go("design");
    const card = await runJob("Step battery", async (c) => {
      await c.getByTestId("input-parameter_set_id").selectOption("");
      await c.getByTestId("input-controller").selectOption("thesis");
    });
    await card.getByTestId("job-propose-comment").fill("thesis controller, for comparison");
    await card.getByTestId("job-propose").click();
    const note = await card.getByTestId("job-proposed").filter({ hasText: "proposed as v" }).textContent();
    const version = Number(/proposed as v(\d+)/.exec(note)[1]);
    await loginAs(REVIEWER.name, REVIEWER.password, "engineer");
    await go("sets");
    await page.getByTestId(`set-row-v${version}`).click();
    assert.match(await page.getByTestId("spec-problems").textContent(), /battery passed 0\/16/);
    assert.ok((await page.getByTestId("evidence-failing").locator("li").count()) > 0);
    await page.getByTestId("review-comment").fill("looked at it");
    await page.getByTestId("approve").click();
    assert.match(await page.getByTestId("review-error").textContent(), /override reason/);
    await screenshot("sets-failing-needs-override");
    await page.getByTestId("override-reason").fill("comparison set for the thesis controller; not for production");
    await page.getByTestId("approve").click();
    await page.getByTestId("set-note").filter({ hasText: `v${version} approved` }).waitFor();
    const history = (await admin("GET", `/api/units/${unitId}/history`)).data;
    const override = history.find((e) => e.action === "parameter_set.override");
    assert.equal(override.actor_name, REVIEWER.name);
    assert.match(override.reason, /comparison set/);
  });

  await t.test("every page at 1440×900 and 1024×768, nothing wider than the screen", async () => {
    const pages = ["units", "live", "calibrate", "identify", "design", "analysis", "sets"];
    for (const [w, h] of [[1440, 900], [1024, 768]]) {
      await page.setViewportSize({ width: w, height: h });
      for (const name of pages) {
        await go(name);
        await page.waitForTimeout(900);
        const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
        assert.ok(overflow <= 1, `${name} at ${w}×${h} is ${overflow}px wider than the screen`);
        // every metric name, diff row and plot legend entry has a glossary definition
        const undefinedNames = await page.locator("[data-undefined]").evaluateAll((els) => els.map((e) => e.getAttribute("data-undefined")));
        assert.deepEqual(undefinedNames, [], `${name}: names without a definition`);
        const bare = await page.locator(".u-legend .u-series:not([title])").count();
        assert.equal(bare, 0, `${name}: plot legend entries without a tooltip`);
        await screenshot(`${w}x${h}-${name}`);
      }
    }
  });
});
