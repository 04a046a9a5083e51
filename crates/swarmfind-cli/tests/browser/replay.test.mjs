// The replay page in a real headless Chromium: it loads with no console errors and no
// network requests, draws every robot of the run, ends on the final positions of
// trajectory.csv, answers the keyboard, is not blank, and draws fast.
//
// REPLAY_DIRS: run output directories (separated by ':'), each with replay.html written
// by `swarmfind replay`. CHROMIUM: the browser (default /usr/bin/chromium).
// REPLAY_MAX_MS: the largest mean time to draw one frame (default 100 ms).

import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const DIRS = (process.env.REPLAY_DIRS || '').split(':').filter(Boolean);
const EXE = process.env.CHROMIUM || '/usr/bin/chromium';
const MAX_MS = Number(process.env.REPLAY_MAX_MS || 100);
const MIN_FPS = Number(process.env.REPLAY_MIN_FPS || 20);
const ARGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
];

// The last recorded instant of trajectory.csv: robot count and positions.
function lastFrame(csvPath) {
  const lines = fs.readFileSync(csvPath, 'utf8').trimEnd().split('\n');
  assert.equal(lines[0].split(',').slice(0, 7).join(','), 't,robot,x,y,vx,vy,member');
  const lastT = lines[lines.length - 1].split(',')[0];
  const rows = [], members = [], firstMembers = [];
  for (let k = lines.length - 1; k > 0; k--) {
    const f = lines[k].split(',');
    if (f[0] !== lastT) break;
    rows[Number(f[1])] = [Number(f[2]), Number(f[3])];
    members[Number(f[1])] = f[6] === '1';
  }
  for (let k = 1; k <= rows.length; k++) firstMembers.push(lines[k].split(',')[6] === '1');
  return { t: Number(lastT), positions: rows, members, firstMembers };
}

// Pixels of the page's canvas in exactly the member and the free colour.
function colourCounts() {
  const c = document.getElementById('canvas');
  const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let member = 0, free = 0;
  for (let i = 0; i < px.length; i += 4) {
    if (px[i] === 0x1f && px[i + 1] === 0x77 && px[i + 2] === 0xb4) member++;
    if (px[i] === 0xff && px[i + 1] === 0x7f && px[i + 2] === 0x0e) free++;
  }
  return { member, free };
}

async function launch() {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'swarmfind-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: EXE,
    headless: true,
    args: ARGS,
    viewport: { width: 1200, height: 800 },
  });
  return { context, profile };
}

test('REPLAY_DIRS names at least one run', () => {
  assert.ok(DIRS.length > 0, 'set REPLAY_DIRS to run directories with replay.html');
});

for (const dir of DIRS) {
  test(`replay page of ${dir}`, async (t) => {
    const file = path.resolve(dir, 'replay.html');
    assert.ok(fs.existsSync(file), `${file} exists`);
    const url = pathToFileURL(file).href;
    const expected = lastFrame(path.join(dir, 'trajectory.csv'));
    const robots = expected.positions.length;
    const { context, profile } = await launch();
    try {
      const page = await context.newPage();
      const errors = [];
      const requests = [];
      page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
      page.on('pageerror', (e) => errors.push(String(e)));
      page.on('request', (r) => requests.push(r.url()));
      await page.goto(url, { waitUntil: 'load' });
      await page.waitForFunction(() => window.swarmfindReplay && window.swarmfindReplay.drawnRobots > 0);

      await t.test('counts the run\'s robots and draws them all', async () => {
        const r = await page.evaluate(() => ({ robots: swarmfindReplay.robots, drawn: swarmfindReplay.drawnRobots }));
        assert.equal(r.robots, robots);
        assert.equal(r.drawn, robots);
      });

      await t.test('draws a heading mark on each unicycle robot, and none without', async () => {
        const header = fs.readFileSync(path.resolve(dir, 'trajectory.csv'), 'utf8').split('\n')[0];
        const scenario = JSON.parse(fs.readFileSync(path.resolve(dir, 'scenario.json'), 'utf8'));
        const unicycles = header.endsWith(',heading,omega') ? scenario.robots.filter((r) => r.unicycle).length : 0;
        const drawn = await page.evaluate(() => swarmfindReplay.drawnHeadings);
        assert.equal(drawn, unicycles);
      });

      await t.test('scrubbing to the end shows the final positions', async () => {
        const end = await page.evaluate(() => swarmfindReplay.end);
        assert.equal(end, expected.t);
        // the scrubber itself, as a person drags it to the right end
        await page.locator('#scrub').fill(String(end));
        let got = await page.evaluate(() => ({ t: swarmfindReplay.time, p: swarmfindReplay.positions() }));
        assert.equal(got.t, expected.t);
        // and through the API
        await page.evaluate(() => swarmfindReplay.seek(0));
        got = await page.evaluate((e) => { swarmfindReplay.seek(e); return { t: swarmfindReplay.time, p: swarmfindReplay.positions() }; }, end);
        assert.equal(got.p.length, robots);
        let worst = 0;
        got.p.forEach((p, i) => {
          const q = expected.positions[i];
          const tol = 1e-3 + 1e-6 * Math.max(Math.abs(q[0]), Math.abs(q[1]));
          const d = Math.max(Math.abs(p[0] - q[0]), Math.abs(p[1] - q[1]));
          worst = Math.max(worst, d);
          assert.ok(d <= tol, `robot ${i}: page (${p}) vs trajectory.csv (${q})`);
        });
        console.log(`# ${dir}: ${robots} robots, final positions within ${worst.toExponential(2)} m`);
      });

      await t.test('free and member robots are flagged as recorded and drawn in their colours', async () => {
        const start = await page.evaluate(() => { swarmfindReplay.seek(swarmfindReplay.start); return swarmfindReplay.members(); });
        assert.deepEqual(start, expected.firstMembers);
        const atStart = await page.evaluate(colourCounts);
        const end = await page.evaluate(() => { swarmfindReplay.seek(swarmfindReplay.end); return swarmfindReplay.members(); });
        assert.deepEqual(end, expected.members);
        const atEnd = await page.evaluate(colourCounts);
        const free0 = start.filter((m) => !m).length, member1 = end.filter((m) => m).length;
        if (free0 > 0) assert.ok(atStart.free > 0, `free robots at the start are drawn in orange: ${JSON.stringify(atStart)}`);
        if (free0 === start.length) assert.equal(atStart.member, 0, 'no member colour when all are free');
        if (member1 > 0) assert.ok(atEnd.member > 0, `members at the end are drawn in blue: ${JSON.stringify(atEnd)}`);
        if (member1 === end.length) assert.equal(atEnd.free, 0, 'no free colour when all are members');
        console.log(`# ${dir}: ${free0} free at the start, ${member1} members at the end`);
      });

      await t.test('keyboard: space plays and pauses, Home/End and arrows seek', async () => {
        await page.locator('canvas').click();
        await page.keyboard.press('Home');
        assert.equal(await page.evaluate(() => swarmfindReplay.time), await page.evaluate(() => swarmfindReplay.start));
        await page.keyboard.press('ArrowRight');
        const stepped = await page.evaluate(() => swarmfindReplay.time);
        assert.ok(stepped > 0, `one frame on: t = ${stepped}`);
        await page.keyboard.press('ArrowLeft');
        assert.equal(await page.evaluate(() => swarmfindReplay.time), 0);
        await page.keyboard.press(' ');
        assert.equal(await page.evaluate(() => swarmfindReplay.playing), true);
        await page.waitForFunction(() => swarmfindReplay.time > 0, null, { timeout: 5000 });
        await page.keyboard.press(' ');
        assert.equal(await page.evaluate(() => swarmfindReplay.playing), false);
        await page.keyboard.press('End');
        assert.equal(await page.evaluate(() => swarmfindReplay.time), expected.t);
      });

      await t.test('draws a frame fast enough to play smoothly', async () => {
        const ms = await page.evaluate(() => swarmfindReplay.benchmark(20));
        console.log(`# ${dir}: ${ms.toFixed(2)} ms per frame (${robots} robots)`);
        assert.ok(ms < MAX_MS, `${ms} ms per frame`);
        // and while playing, frames as the browser paints them
        const fps = await page.evaluate(async () => {
          const r = swarmfindReplay;
          r.setSpeed((r.end - r.start) / 20);
          r.seek(r.start);
          const d0 = r.draws, t0 = performance.now();
          r.play();
          await new Promise((done) => setTimeout(done, 2000));
          r.pause();
          return (r.draws - d0) / ((performance.now() - t0) / 1000);
        });
        console.log(`# ${dir}: ${fps.toFixed(1)} frames per second while playing`);
        assert.ok(fps >= MIN_FPS, `${fps} frames per second`);
      });

      await page.evaluate(() => swarmfindReplay.seek(swarmfindReplay.start + 0.6 * (swarmfindReplay.end - swarmfindReplay.start)));
      const shot = await page.screenshot();
      fs.writeFileSync(path.resolve(dir, 'replay-screenshot.png'), shot);

      await t.test('no console errors, no network requests', () => {
        assert.deepEqual(errors, []);
        assert.deepEqual(requests.filter((u) => u !== url), []);
      });

      await t.test('the screenshot is not blank', async () => {
        const probe = await context.newPage();
        const stats = await probe.evaluate(async (b64) => {
          const blob = await (await fetch('data:image/png;base64,' + b64)).blob();
          const img = await createImageBitmap(blob);
          const c = new OffscreenCanvas(img.width, img.height);
          const g = c.getContext('2d');
          g.drawImage(img, 0, 0);
          const px = g.getImageData(0, 0, img.width, img.height).data;
          const colours = new Set();
          let ink = 0;
          for (let i = 0; i < px.length; i += 4) {
            const key = (px[i] << 16) | (px[i + 1] << 8) | px[i + 2];
            colours.add(key);
            if (key !== 0xfcfcfc && key !== 0xffffff && key !== 0xf4f4f4) ink++;
          }
          return { colours: colours.size, ink, total: px.length / 4 };
        }, shot.toString('base64'));
        assert.ok(stats.colours >= 30, `${stats.colours} colours`);
        assert.ok(stats.ink * 100 > stats.total, `${stats.ink} of ${stats.total} pixels drawn`);
        await probe.close();
      });
    } finally {
      await context.close();
      fs.rmSync(profile, { recursive: true, force: true });
    }
  });
}
