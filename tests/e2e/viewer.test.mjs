// End-to-end test of the viewer (issue #5): rsv serve on a simulated film, the page in
// headless Chromium through playwright-core. It waits for the full-resolution image, orbits
// with the mouse, edits the transfer function, checks the image changed each time, traces a
// ray, shows a slice, saves the settings as config.txt + color.txt and a PNG with 'b',
// checks a screenshot is not blank, and prints the latencies from a camera change to the
// first preview and to the final image.
// Usage: node viewer.test.mjs RSV DATA.h5
import { execFileSync, spawn } from 'node:child_process';
import { readFileSync, statSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const [rsv, data] = process.argv.slice(2);
const failures = [];
const check = (ok, msg) => { if (!ok) { failures.push(msg); console.error('FAIL:', msg); } };

const server = spawn(rsv, ['serve', data, '--threshold', '10', '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve, reject) => {
  let out = '';
  server.stdout.on('data', (d) => { out += d; const m = out.match(/open (http:\/\/\S+)/); if (m) resolve(m[1]); });
  server.on('exit', (code) => reject(new Error(`rsv serve exited with ${code}`)));
  setTimeout(() => reject(new Error('rsv serve printed no address in 60 s')), 60000);
});
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-quic',
         '--no-first-run', '--disable-component-update', '--disable-sync'],
});
const latencies = [];
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 }, acceptDownloads: true });
  page.on('pageerror', (e) => check(false, `page error: ${e.message}`));
  await page.goto(url);
  const waitFinal = async (what) => {
    await page.waitForFunction(() => window.rsv && window.rsv.stats.final && window.rsv.stats.seq === window.rsv.seq,
                               null, { timeout: 60000 });
    const s = await page.evaluate(() => ({ ...window.rsv.stats }));
    latencies.push({ what, firstMs: Math.round(s.firstMs), finalMs: Math.round(s.finalMs), renderS: s.seconds });
    return s;
  };
  const pixels = () => page.evaluate(() => {
    const c = document.getElementById('image'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let lit = 0, sum = 0;
    for (let i = 0; i < d.length; i += 4) { const v = d[i] + d[i + 1] + d[i + 2]; sum += v * (i % 997); if (v > 30) lit++; }
    return { lit, sum, w: c.width };
  });
  await waitFinal('first view');
  const first = await pixels();
  check(first.w === 1024, `the canvas is ${first.w} wide, not 1024`);
  check(first.lit > 500, `the first image is nearly black (${first.lit} lit pixels)`);

  // the preset menu is the library's colormaps in its order, as /api/info lists them and as
  // `rsv slice --help` prints them from the library's table
  const help = execFileSync(rsv, ['slice', '--help'], { encoding: 'utf8' }).split('\n').find((l) => l.includes('--colormap NAME'));
  const library = (help || '').replace(/.*--colormap NAME\s+/, '').split(', ').map((n) => n.replace(' (default)', '').trim());
  const menu = await page.evaluate(() => [...document.getElementById('preset').options].map((o) => o.value));
  const listed = await page.evaluate(() => window.rsv.info.colormap_names);
  check(library.length >= 6 && JSON.stringify(menu) === JSON.stringify(library) && JSON.stringify(listed) === JSON.stringify(library),
        `the preset menu ${JSON.stringify(menu)}, /api/info ${JSON.stringify(listed)}, the library ${JSON.stringify(library)}`);

  // the box's labels: every axis named, ticks, none over another, all on the canvas; and a
  // close-up (the eye inside the box near a corner) still ticks the edges it sees
  const overlapping = (ls) => ls.filter((a, i) => ls.some((b, j) => j < i && a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1));
  for (const what of ['default view', 'close-up']) {
    const ls = await page.evaluate((closeUp) => {
      if (closeUp) {
        const { lo, hi } = window.rsv.bounds || window.rsv.info, v = window.rsv.view;
        const saved = { eye: v.eye, forward: v.forward };
        v.eye = lo.map((x, a) => x + 0.8 * (hi[a] - x));
        v.forward = lo.map((x, a) => x + 0.97 * (hi[a] - x) - v.eye[a] + (a === 0 ? 0.03 * (hi[0] - lo[0]) : 0));
        drawOverlay();
        const labels = window.rsv.overlayLabels.slice();
        Object.assign(v, saved);
        drawOverlay();
        return labels;
      }
      return window.rsv.overlayLabels.slice();
    }, what === 'close-up');
    const names = ls.filter((l) => l.kind === 'name').map((l) => l.axis), ticks = ls.filter((l) => l.kind === 'tick');
    check(names.length >= (what === 'close-up' ? 2 : 3) && ticks.length >= 3, `${what}: the box's labels: ${JSON.stringify(ls.map((l) => l.text))}`);
    check(overlapping(ls).length === 0, `${what}: labels overlap: ${JSON.stringify(overlapping(ls))}`);
    check(ls.every((l) => l.x0 >= 0 && l.y0 >= 0 && l.x1 <= 1024 && l.y1 <= 1024), `${what}: a label off the canvas`);
  }

  // orbit with the mouse
  const box = await page.locator('#image').boundingBox();
  check(Math.abs(box.width - box.height) < 1, `the image is not square on the page: ${box.width} x ${box.height}`);
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let k = 1; k <= 10; k++) await page.mouse.move(cx + 12 * k, cy + 3 * k);
  await page.mouse.up();
  const orbitSeq = await page.evaluate(() => window.rsv.seq);
  await waitFinal('orbit');
  const orbited = await pixels();
  check(orbited.sum !== first.sum, 'orbiting did not change the image');
  check(orbitSeq >= 2, `the orbit sent ${orbitSeq - 1} views`);

  // one more camera change, timed alone
  await page.keyboard.press('w');
  await waitFinal('key w');

  // edit the transfer function: drag its middle control point up
  const tfBox = await page.locator('#tf').boundingBox();
  const point = await page.evaluate(() => { const tf = window.rsv.view.tf, p = tf[Math.floor(tf.length / 2)]; return [p[0], p[4]]; });
  const px = tfBox.x + point[0] * tfBox.width, py = tfBox.y + (1 - point[1] / 255) * tfBox.height;
  await page.mouse.move(px, py);
  await page.mouse.down();
  await page.mouse.move(px, tfBox.y + 5, { steps: 5 });
  await page.mouse.up();
  await waitFinal('transfer function');
  const edited = await pixels();
  check(edited.sum !== orbited.sum, 'editing the transfer function did not change the image');

  // save the full-resolution PNG with 'b'
  await page.locator('#image').focus();
  const [download] = await Promise.all([page.waitForEvent('download'), page.keyboard.press('b')]);
  const dir = mkdtempSync(join(tmpdir(), 'rsv-e2e-'));
  const saved = join(dir, 'saved.png');
  await download.saveAs(saved);
  const png = readFileSync(saved);
  check(png.subarray(1, 4).toString() === 'PNG', 'the saved file is not a PNG');
  check(png.readUInt32BE(16) === 1024 && png.readUInt32BE(20) === 1024, 'the saved PNG is not 1024x1024');
  const chunk = png.indexOf('iTXtrsv:view');
  check(chunk > 0, 'the saved PNG carries no rsv:view chunk');
  if (chunk > 0) {
    const len = png.readUInt32BE(chunk - 4), body = png.subarray(chunk + 4, chunk + 4 + len).toString();
    const view = JSON.parse(body.slice(body.indexOf('{')));
    check(view.width === 1024 && Array.isArray(view.eye) && Array.isArray(view.tf) && view.threshold === 10,
          `the saved PNG's view: ${JSON.stringify(view).slice(0, 200)}`);
  }

  // a new threshold re-filters: the box drawn and the sample count follow it
  const before = await page.evaluate(() => ({ b: window.rsv.bounds, n: window.rsv.samples, h: (window.rsv.histogram || window.rsv.info.histogram).reduce((a, x) => a + x, 0) }));
  await page.locator('#threshold').fill('300');
  await page.locator('#threshold').dispatchEvent('change');
  await waitFinal('threshold 300');
  await page.waitForFunction(() => window.rsv.histogram, null, { timeout: 30000 });
  const after = await page.evaluate(() => ({ b: window.rsv.bounds, n: window.rsv.samples, h: window.rsv.histogram.reduce((a, x) => a + x, 0) }));
  check(after.h === after.n && after.h < before.h, `the histogram did not follow the threshold: ${before.h} -> ${after.h} (${after.n} samples)`);
  check(before.n > 0 && after.n > 0 && after.n < before.n, `the sample count did not follow the threshold: ${before.n} -> ${after.n}`);
  check(after.b && before.b && JSON.stringify(after.b) !== JSON.stringify(before.b),
        `the box did not follow the threshold: ${JSON.stringify(before.b)} -> ${JSON.stringify(after.b)}`);

  // the readout under the cursor: Q and I of the first point the TF shows along the ray, inside
  // the data's box; the colour bar and the TF editor's axis in counts
  const lit = await page.evaluate(() => { // the brightest pixel of the image: something is there
    const c = document.getElementById('image'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let best = 0, at = 0;
    for (let i = 0; i < d.length; i += 4) { const v = d[i] + d[i + 1] + d[i + 2]; if (v > best) { best = v; at = i / 4; } }
    window.rsv.readout = null;
    return { i: at % c.width, j: Math.floor(at / c.width), w: c.width };
  });
  await page.mouse.move(box.x + ((lit.i + 0.5) / lit.w) * box.width, box.y + ((lit.j + 0.5) / lit.w) * box.height);
  await page.waitForFunction(() => window.rsv.readout && window.rsv.readout.q, null, { timeout: 30000 });
  const ro = await page.evaluate(() => ({ r: window.rsv.readout, text: document.getElementById('readout').textContent,
                                          lo: window.rsv.info.lo, hi: window.rsv.info.hi }));
  check(ro.r.value > 0 && ro.r.q.every((x, a) => x >= ro.lo[a] - 0.05 && x <= ro.hi[a] + 0.05),
        `the readout under the cursor: ${JSON.stringify(ro)}`);
  check(/^Q \(.*\) .* I [0-9.e+]+ counts$/.test(ro.text), `the readout says: ${ro.text}`);
  const bars = await page.evaluate(() => ({ bar: window.rsv.colorbarTicks, tf: window.rsv.tfTicks, max: window.rsv.info.intensity_max }));
  check(bars.bar.length >= 2 && bars.bar[0] === '1' && bars.bar.length === Math.floor(Math.log10(bars.max) + 1e-9) + 1,
        `the colour bar's ticks in counts: ${JSON.stringify(bars)}`);
  check(bars.tf.length >= 2 && bars.tf[0] === '1', `the TF editor's axis in counts: ${JSON.stringify(bars.tf)}`);

  // trace mode: 't', then a click on the image plots the ray's profile
  await page.locator('#image').focus();
  await page.keyboard.press('t');
  await page.mouse.click(cx, cy);
  await page.waitForFunction(() => {
    const c = document.getElementById('trace'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    for (let i = 3; i < d.length; i += 4) if (d[i] > 0) return true;
    return false;
  }, null, { timeout: 30000 });
  const axes = await page.evaluate(() => window.rsv.traceAxes);
  check(axes && axes.t.length === 3 && axes.t.every((x) => Number.isFinite(+x)) && Number.isFinite(+axes.value),
        `the trace plot's axes have no numbers: ${JSON.stringify(axes)}`);
  await page.keyboard.press('t');
  // the slice view beside the 3D view
  await page.locator('#slice-show').click();
  await page.waitForFunction(() => document.getElementById('slice').naturalWidth > 300, null, { timeout: 30000 });
  // the line-profile tool: two clicks inside the slice's plot, then the field along the line
  const sb = await page.locator('#slice').boundingBox();
  const plot = await page.evaluate(() => ({ plot: window.rsv.slice.plot, w: document.getElementById('slice').naturalWidth,
                                            h: document.getElementById('slice').naturalHeight }));
  const at = (fx, fy) => [sb.x + ((plot.plot[0] + fx * plot.plot[2]) / plot.w) * sb.width,
                          sb.y + ((plot.plot[1] + fy * plot.plot[3]) / plot.h) * sb.height];
  await page.mouse.click(...at(0.1, 0.5));
  await page.mouse.click(...at(0.9, 0.5));
  await page.waitForFunction(() => window.rsv.profile, null, { timeout: 30000 });
  const prof = await page.evaluate(() => ({ p: window.rsv.profile, sl: window.rsv.slice }));
  check(prof.p.s.length === 200 && prof.p.value.length === 200 && prof.p.s[0] === 0,
        `the profile: ${JSON.stringify(prof.p).slice(0, 200)}`);
  const expect = (fx, fy) => prof.sl.origin.map((o, a) => o + fx * prof.sl.u[a] + (1 - fy) * prof.sl.v[a]);
  const near = (p, q) => p.every((x, a) => Math.abs(x - q[a]) < 0.02 * Math.hypot(...prof.sl.u));
  check(near(prof.p.from, expect(0.1, 0.5)) && near(prof.p.to, expect(0.9, 0.5)),
        `the profile's ends ${JSON.stringify([prof.p.from, prof.p.to])} are not the points clicked`);
  // the slice planes inside the 3D view: three orthogonal planes drawn on the overlay
  await page.locator('#slice-3d').check();
  const planes = await page.evaluate(() => window.rsv.planesDrawn);
  check(planes === 3, `the 3D view shows ${planes} slice planes, not 3`);

  // the lattice panel: a bad cell is refused with its reason; a cubic cell of side pi
  // (2 pi UB = 2 I: h, k, l = Q / 2) puts the box, the readout, the slice and the profile in
  // h, k, l
  await page.fill('#lattice', '4,4');
  await page.locator('#lattice-apply').click();
  check(/6 numbers/.test(await page.locator('#error').textContent()), 'a 2-number lattice is not refused');
  await page.fill('#lattice', '4,4,4,90,90,200');
  await page.locator('#lattice-apply').click();
  await page.waitForFunction(() => /\(0, 180\)/.test(document.getElementById('error').textContent), null, { timeout: 10000 });
  await page.fill('#lattice', `${Math.PI},${Math.PI},${Math.PI},90,90,90`);
  await page.locator('#lattice-apply').click();
  await page.waitForFunction(() => window.rsv.lattice, null, { timeout: 10000 });
  const hk = await page.evaluate(() => ({ labels: window.rsv.overlayLabels.slice(), m: window.rsv.lattice.m,
                                          err: document.getElementById('error').textContent,
                                          planes: [...document.getElementById('slice-plane').options].map((o) => o.textContent) }));
  check(hk.m.every((x, k) => Math.abs(x - (k % 4 === 0 ? 2 : 0)) < 1e-12) && !hk.err, `the lattice: ${JSON.stringify(hk.m)} ${hk.err}`);
  const hkNames = hk.labels.filter((l) => l.kind === 'name').map((l) => l.text);
  check(hkNames.length >= 2 && hkNames.every((t) => / \(r\.l\.u\.\)$/.test(t)) && hk.labels.some((l) => l.kind === 'tick' && 'hkl'.includes(l.axis)),
        `the box in h, k, l: ${JSON.stringify(hk.labels.map((l) => l.text))}`);
  check(overlapping(hk.labels).length === 0, `h, k, l labels overlap: ${JSON.stringify(overlapping(hk.labels))}`);
  check(JSON.stringify(hk.planes) === '["hk","hl","kl"]', `the slice planes in h, k, l: ${hk.planes}`);
  const lit2 = await page.evaluate(() => { // the brightest pixel of the image now
    const c = document.getElementById('image'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let best = 0, at = 0;
    for (let i = 0; i < d.length; i += 4) { const v = d[i] + d[i + 1] + d[i + 2]; if (v > best) { best = v; at = i / 4; } }
    window.rsv.readout = null;
    return { i: at % c.width, j: Math.floor(at / c.width), w: c.width };
  });
  const box2 = await page.locator('#image').boundingBox(); // (the page may have scrolled)
  await page.mouse.move(box2.x + ((lit2.i + 0.5) / lit2.w) * box2.width, box2.y + ((lit2.j + 0.5) / lit2.w) * box2.height);
  await page.waitForFunction(() => window.rsv.readout && window.rsv.readout.q, null, { timeout: 30000 });
  const rh = await page.evaluate(() => ({ r: window.rsv.readout, text: document.getElementById('readout').textContent }));
  check(rh.r.hkl.every((x, a) => Math.abs(x - rh.r.q[a] / 2) < 1e-9) && /HKL \(/.test(rh.text), `the readout in h, k, l: ${JSON.stringify(rh)}`);
  await page.evaluate(() => { window.rsv.profile = null; });
  await page.locator('#slice-show').click();
  await page.waitForFunction(() => window.rsv.slice && window.rsv.slice.lattice.ub, null, { timeout: 30000 });
  await page.waitForFunction(() => document.getElementById('slice').complete, null, { timeout: 30000 });
  // (the box: the samples' own h, k, l from the server, here their Q box halved)
  const shk = await page.evaluate(() => ({ sl: window.rsv.slice, L: window.rsv.lattice, ...window.rsv.info }));
  check(shk.L.lo.every((x, a) => Math.abs(x - shk.lo[a] / 2) < 1e-6 && Math.abs(shk.L.hi[a] - shk.hi[a] / 2) < 1e-6) &&
        Math.abs(shk.sl.origin[0] - shk.L.lo[0]) < 1e-9 && Math.abs(shk.sl.u[0] - (shk.L.hi[0] - shk.L.lo[0])) < 1e-9,
        `the slice in h, k, l starts at the box's h: ${JSON.stringify(shk)}`);
  const sb2 = await page.locator('#slice').boundingBox();
  const at2 = (fx, fy) => [sb2.x + ((plot.plot[0] + fx * plot.plot[2]) / plot.w) * sb2.width,
                           sb2.y + ((plot.plot[1] + fy * plot.plot[3]) / plot.h) * sb2.height];
  await page.mouse.click(...at2(0.2, 0.5));
  await page.mouse.click(...at2(0.8, 0.5));
  await page.waitForFunction(() => window.rsv.profile, null, { timeout: 30000 });
  const phk = await page.evaluate(() => window.rsv.profile);
  const exp2 = (fx, fy) => shk.sl.origin.map((o, a) => o + fx * shk.sl.u[a] + (1 - fy) * shk.sl.v[a]);
  const nearH = (p, q) => p.every((x, a) => Math.abs(x - q[a]) < 0.02 * Math.hypot(...shk.sl.u));
  check(phk.hkl && nearH(phk.from, exp2(0.2, 0.5)) && nearH(phk.to, exp2(0.8, 0.5)) &&
        Math.abs(phk.s[phk.s.length - 1] - 2 * Math.hypot(...phk.to.map((x, a) => x - phk.from[a]))) < 1e-9,
        `the profile in h, k, l (its length in Q twice its length in h, k, l): ${JSON.stringify(phk).slice(0, 300)}`);
  if (process.env.RSV_E2E_SHOT) await page.screenshot({ path: process.env.RSV_E2E_SHOT.replace(/\.png$/, '-hkl.png') });
  await page.locator('#lattice-clear').click();
  const back = await page.evaluate(() => window.rsv.overlayLabels.filter((l) => l.kind === 'name').map((l) => l.text));
  check(back.every((t) => /^Q[xyz] /.test(t)), `back in Q: ${back}`);

  // save volume: the field on a 64^3 grid as a .npy (numpy's header, float32, C order)
  await page.selectOption('#volume-size', '64');
  const [vol] = await Promise.all([page.waitForEvent('download'), page.locator('#save-volume').click()]);
  const volPath = join(dir, 'volume.npy');
  await vol.saveAs(volPath);
  const npy = readFileSync(volPath), hlen = npy.readUInt16LE(8), header = npy.subarray(10, 10 + hlen).toString();
  check(npy.subarray(1, 6).toString() === 'NUMPY' && header.includes("'descr': '<f4'") && header.includes('(64, 64, 64)') &&
        npy.length === 10 + hlen + 4 * 64 ** 3, `the saved volume: ${vol.suggestedFilename()} ${npy.length} bytes, ${header}`);
  const vals = new Float32Array(npy.buffer.slice(npy.byteOffset + 10 + hlen, npy.byteOffset + npy.length));
  check(vals.some((x) => x > 0) && vals.some((x) => Number.isNaN(x)), 'the saved volume has no values, or no empty voxels');

  // settings as legacy files: two downloads, config.txt and color.txt
  const names = [];
  page.on('download', (d) => names.push(d.suggestedFilename()));
  await page.locator('#save-legacy').click();
  for (let k = 0; k < 50 && names.length < 2; k++) await page.waitForTimeout(100);
  check(names.includes('config.txt') && names.includes('color.txt'), `legacy settings downloads: ${names}`);

  // a screenshot that is not blank
  const shot = process.env.RSV_E2E_SHOT || join(dir, 'screenshot.png');
  await page.screenshot({ path: shot });
  check(statSync(shot).size > 20000, `the screenshot is ${statSync(shot).size} bytes: blank?`);
  const errorText = await page.locator('#error').textContent();
  check(!errorText, `the page shows an error: ${errorText}`);
} catch (e) {
  check(false, String(e.stack || e));
} finally {
  await browser.close();
  server.kill('SIGTERM');
}
for (const l of latencies) console.log(`latency ${l.what}: first preview ${l.firstMs} ms, final ${l.finalMs} ms (render ${l.renderS.toFixed(3)} s)`);
if (failures.length) { console.error(`viewer e2e: ${failures.length} failures`); process.exit(1); }
console.log('viewer e2e: ok');
process.exit(0);
