// Drives a generated replay page in headless Chromium (playwright-core) and checks it against
// the run's own files: after "next round" and "end of round" the drawn agent positions equal the
// recorded trajectory's last step of that round, the shown outcome equals rounds.csv, and the
// page made no network request. Usage: node replay_check.mjs RESULTS_DIR CONDITION DYAD PAGE
import { chromium } from "playwright-core";
import fs from "node:fs";
import path from "node:path";

const [results, condition, dyadArg, page] = process.argv.slice(2);
const dyad = Number(dyadArg);
const fail = (msg) => { console.error("replay check FAILED: " + msg); process.exit(1); };

// rounds.csv: condition,dyad,round,high_at,action_1,action_2,state_1,state_2,payoff_1,payoff_2,outcome,...
const rounds = fs.readFileSync(path.join(results, "rounds.csv"), "utf8").trim().split("\n").slice(1)
  .map((l) => l.split(",")).filter((f) => f[0] === condition && Number(f[1]) === dyad)
  .map((f) => ({ round: Number(f[2]), outcome: f[10] }));
const traj = fs.readFileSync(path.join(results, "trajectories", `${condition}-dyad${dyad}.csv`), "utf8")
  .trim().split("\n").slice(2).map((l) => l.split(",").map(Number));
const lastStep = (round) => { const rows = traj.filter((r) => r[0] === round); return rows[rows.length - 1]; };

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const ctx = await browser.newContext();
const p = await ctx.newPage();
const url = "file://" + path.resolve(page);
const requests = [];
p.on("request", (r) => { if (r.url() !== url) requests.push(r.url()); });
const errors = [];
p.on("pageerror", (e) => errors.push(String(e)));
await p.goto(url);

async function check(round, how) {
  const s = await p.evaluate(() => ({ drawn: window.crl.lastDrawn, outcome: document.getElementById("outcome").dataset.outcome }));
  const want = lastStep(round);
  if (!want) fail(`no trajectory rows for round ${round}`);
  if (s.drawn.round !== round) fail(`${how}: page shows round ${s.drawn.round}, expected ${round}`);
  if (s.drawn.step !== want[1]) fail(`${how}: page at step ${s.drawn.step}, the round ends at step ${want[1]}`);
  for (let a = 0; a < 2; a++) {
    const [x, y] = s.drawn.agents[a].world;
    const [wx, wy] = [want[2 + 4 * a], want[3 + 4 * a]];
    if (Math.abs(x - wx) > 1e-4 || Math.abs(y - wy) > 1e-4) fail(`${how}: agent ${a + 1} drawn at (${x}, ${y}), recorded (${wx}, ${wy})`);
    const [px, py] = await p.evaluate(([x, y]) => window.crl.px(x, y), [wx, wy]);
    const [dx, dy] = s.drawn.agents[a].pixel;
    if (Math.abs(px - dx) > 0.01 || Math.abs(py - dy) > 0.01) fail(`${how}: agent ${a + 1} drawn at pixel (${dx}, ${dy}), expected (${px}, ${py})`);
  }
  const expect = rounds.find((r) => r.round === round).outcome;
  if (s.outcome !== expect) fail(`${how}: shown outcome ${s.outcome}, rounds.csv says ${expect}`);
  console.log(`ok: ${how}: round ${round}, step ${s.drawn.step}, outcome ${s.outcome}`);
}

// The buttons: next round, then step to the end of the round.
await p.click("#next");
await p.click("#end");
await check(2, "buttons");
// The keyboard: next round, end of round.
await p.keyboard.press("]");
await p.keyboard.press("End");
await check(3, "keys");
// The timeline jumps to a round when clicked.
const last = rounds[rounds.length - 1].round;
await p.click(`#timeline div[data-round="${last}"]`);
await p.keyboard.press("End");
await check(last, "timeline");
// Stepping back moves one recorded step.
await p.keyboard.press("ArrowLeft");
const back = await p.evaluate(() => window.crl.lastDrawn.step);
const rows = traj.filter((r) => r[0] === last);
if (back !== rows[rows.length - 2][1]) fail(`step back shows step ${back}, expected ${rows[rows.length - 2][1]}`);
// Play advances.
await p.keyboard.press("Home");
await p.keyboard.press(" ");
await p.waitForTimeout(400);
await p.keyboard.press(" ");
const played = await p.evaluate(() => window.crl.lastDrawn.step);
if (!(played > 0)) fail("play did not advance");
await browser.close();
if (errors.length) fail("page errors: " + errors.join("; "));
if (requests.length) fail("the page made network requests: " + requests.join(", "));
console.log("ok: no network requests; replay check passed");
