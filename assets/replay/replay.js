// cablesweep replay: the page's app (embedded by src/replay/page.rs). Reads the data block
// #replay-data, loads the embedded three.js modules as blob: URLs, draws the runs and exposes
// its state in #replay-probe (the headless-browser test reads it: tests/replay_browser.rs).

const errors = window.replayErrors || [];
const $ = (id) => document.getElementById(id);

// Low → high tension; saturated colours only, so the cable is told apart from the grey grid
// and tracks (the browser test relies on that).
const COLORMAP = [
  [0.0, [63, 127, 255]],
  [0.25, [34, 201, 214]],
  [0.5, [143, 224, 74]],
  [0.75, [255, 176, 0]],
  [1.0, [255, 45, 45]],
];
const BACKGROUND = 0x15181e;
const C_TRACK = 0xc9b8ff;
const P_TRACK = 0xaeb4bf;
const CABLE_WIDTH_PX = 4;

const EVENT_NAMES = {
  payout_start: 'payout starts (tension at Ĉ reaches T̄)',
  payout_stop: 'payout stops',
  payout_freeze: 'payout frozen',
  container_empty: 'container empty: the arrest',
  disconnect_c: 'cable let go at Ĉ',
  disconnect_p: 'cable let go at P',
  release_p: 'link released at P̄',
  split_c: 'link split off at Ĉ',
};
// kinds that happen once per link: counted, not listed
const LINK_EVENTS = { release_p: 'links released at P̄', split_c: 'links split off at Ĉ' };

async function loadModules() {
  const urls = {};
  for (const el of document.querySelectorAll('script[data-module]')) {
    const name = el.dataset.module;
    const text = el.textContent.replace(/(\bfrom\s*)(['"])([^'"]+)\2/g, (m, from, q, spec) => {
      const key = spec === 'three' ? 'three' : spec.split('/').pop();
      if (!(key in urls)) throw new Error(`${name} imports ${spec}, which is not embedded before it`);
      return `${from}"${urls[key]}"`;
    });
    urls[name] = URL.createObjectURL(new Blob([text], { type: 'text/javascript' }));
  }
  const names = ['three', 'LineSegmentsGeometry.js', 'LineMaterial.js', 'LineSegments2.js', 'OrbitControls.js'];
  const mods = await Promise.all(names.map((n) => import(urls[n])));
  return {
    THREE: mods[0],
    LineSegmentsGeometry: mods[1].LineSegmentsGeometry,
    LineMaterial: mods[2].LineMaterial,
    LineSegments2: mods[3].LineSegments2,
    OrbitControls: mods[4].OrbitControls,
  };
}

function f32(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}

function colorOf(u) {
  u = Math.min(1, Math.max(0, Number.isFinite(u) ? u : 0));
  for (let i = 1; i < COLORMAP.length; i++) {
    const [u1, c1] = COLORMAP[i];
    if (u <= u1) {
      const [u0, c0] = COLORMAP[i - 1];
      const s = (u - u0) / (u1 - u0);
      return c0.map((a, k) => a + s * (c1[k] - a));
    }
  }
  return COLORMAP[COLORMAP.length - 1][1];
}

// 1, 2, 5 × 10^k at or above x
function niceCeil(x) {
  if (!(x > 0)) return 1;
  const p = Math.pow(10, Math.floor(Math.log10(x)));
  for (const m of [1, 2, 2.5, 5, 10]) if (m * p >= x * (1 - 1e-9)) return m * p;
  return 10 * p;
}

// a short label: three significant digits, no trailing zeros ("12.5", "−16", "0.02")
function nice(x) {
  if (!Number.isFinite(x)) return '–';
  return String(Number(x.toPrecision(3))).replace('-', '−');
}

function fmt(x, digits = 3) {
  if (x === null || x === undefined || !Number.isFinite(x)) return '–';
  const a = Math.abs(x);
  if (a !== 0 && (a >= 1e5 || a < 1e-3)) return x.toExponential(2);
  return x.toFixed(a >= 100 ? Math.min(1, digits) : digits);
}

// index of the last element of the increasing array `a` at or below x (−1: none)
function lastAtOrBelow(a, x) {
  let lo = 0, hi = a.length - 1, ans = -1;
  while (lo <= hi) {
    const mid = (lo + hi) >> 1;
    if (a[mid] <= x) { ans = mid; lo = mid + 1; } else hi = mid - 1;
  }
  return ans;
}

function interp(ts, vs, t) {
  const i = lastAtOrBelow(ts, t);
  if (i < 0) return vs.length ? vs[0] : NaN;
  if (i >= ts.length - 1) return vs[ts.length - 1];
  const s = (t - ts[i]) / (ts[i + 1] - ts[i]);
  return vs[i] + s * (vs[i + 1] - vs[i]);
}

function percentile(values, q) {
  const v = values.filter((x) => Number.isFinite(x)).sort((a, b) => a - b);
  if (!v.length) return 0;
  return v[Math.min(v.length - 1, Math.floor(q * v.length))];
}

function prepareRun(r, index) {
  const fr = r.frames;
  return {
    ...r,
    index,
    frameT: fr.t_s,
    start: fr.start,
    xyz: f32(fr.xyz_m),
    tension: f32(fr.tension_n),
    trackT: r.c_track.t_s,
    cXyz: f32(r.c_track.xyz_m),
    pXyz: f32(r.p_track.xyz_m),
    visible: true,
  };
}

function trackPoint(run, xyz, t) {
  const ts = run.trackT;
  const i = Math.max(0, Math.min(ts.length - 2, lastAtOrBelow(ts, t)));
  const s = ts[i + 1] > ts[i] ? Math.min(1, Math.max(0, (t - ts[i]) / (ts[i + 1] - ts[i]))) : 0;
  return [0, 1, 2].map((k) => xyz[3 * i + k] + s * (xyz[3 * i + 3 + k] - xyz[3 * i + k]));
}

async function main() {
  const data = JSON.parse($('replay-data').textContent);
  const runs = data.runs.map(prepareRun);
  const { THREE, LineSegmentsGeometry, LineMaterial, LineSegments2, OrbitControls } = await loadModules();
  const tEnd = Math.max(...runs.map((r) => r.end_s), 0);

  // bounds of everything drawn
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const grow = (a) => {
    for (let i = 0; i + 2 < a.length; i += 3)
      for (let k = 0; k < 3; k++) {
        const v = a[i + k];
        if (Number.isFinite(v)) { lo[k] = Math.min(lo[k], v); hi[k] = Math.max(hi[k], v); }
      }
  };
  for (const r of runs) { grow(r.xyz); grow(r.cXyz); grow(r.pXyz); }
  if (!Number.isFinite(lo[0])) { lo.fill(-1); hi.fill(1); }
  const center = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
  const extent = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1);
  const radius = 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) || 1;

  // colour scale: the 99th percentile of every link tension of every frame (an arrest's
  // peak would leave the rest of the run in one colour), or T̄, or the run's maximum
  const allTension = [];
  for (const r of runs) for (let i = 0; i < r.tension.length; i += Math.max(1, Math.floor(r.tension.length / 50000))) allTension.push(r.tension[i]);
  const tbar = Math.max(...runs.map((r) => r.tension_limit_n || 0));
  const runMax = Math.max(...runs.map((r) => (Number.isFinite(r.max_tension_n) ? r.max_tension_n : 0)), 0);
  const scales = [
    ['auto', `99th percentile (${nice(niceCeil(percentile(allTension, 0.99)))} N)`, niceCeil(percentile(allTension, 0.99))],
    ['tbar', `2 T̄ (${nice(2 * tbar)} N)`, 2 * tbar],
    ['max', `the runs' maximum (${nice(niceCeil(runMax))} N)`, niceCeil(runMax)],
  ].filter((s) => s[2] > 0);
  if (!scales.length) scales.push(['unit', '1 N', 1]);
  for (const [key, label] of scales) $('scale').add(new Option(label, key));
  // T̄ first: the tension the deployment is run to, the arrest beyond it drawn red
  scales.sort((a, b) => (a[0] === 'tbar' ? -1 : b[0] === 'tbar' ? 1 : 0));
  $('scale').innerHTML = '';
  for (const [key, label] of scales) $('scale').add(new Option(label, key));
  let scaleMax = scales[0][2];

  // renderer, scene, camera, controls
  // `size=WxH` in the URL fixes the drawing's size (a test's screenshot and its probe then
  // share one projection whatever the window); else the drawing fills the window
  const fixed = /^(\d+)x(\d+)$/.exec(new URLSearchParams(location.hash.slice(1) || location.search.slice(1)).get('size') || '');
  const viewW = () => (fixed ? Number(fixed[1]) : innerWidth);
  const viewH = () => (fixed ? Number(fixed[2]) : innerHeight);
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(viewW(), viewH());
  $('view').appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(BACKGROUND);
  const camera = new THREE.PerspectiveCamera(35, viewW() / viewH(), radius / 1000, radius * 100);
  const controls = new OrbitControls(camera, renderer.domElement);
  const views = {
    reset: [0.3, 0.45, 1.0],
    top: [0, 1, 1e-3],
    side: [0, 0, 1],
  };
  // the box's corners fill 90 % of the view: a few steps of distance × (extent in NDC / 0.9)
  const corners = [];
  for (const x of [lo[0], hi[0]]) for (const y of [lo[1], hi[1]]) for (const z of [lo[2], hi[2]]) corners.push(new THREE.Vector3(x, y, z));
  const setView = (name) => {
    const d = new THREE.Vector3(...views[name]).normalize();
    let dist = 2 * radius / Math.tan(THREE.MathUtils.degToRad(camera.fov / 2));
    for (let it = 0; it < 6; it++) {
      camera.position.copy(center).addScaledVector(d, dist);
      camera.lookAt(center);
      camera.updateMatrixWorld();
      let m = 0;
      for (const c of corners) {
        const v = c.clone().project(camera);
        m = Math.max(m, Math.abs(v.x), Math.abs(v.y));
      }
      if (!(m > 0)) break;
      dist *= Math.min(4, Math.max(0.25, m / 0.9));
    }
    controls.target.copy(center);
    controls.update();
    render();
  };

  // ground grid under everything, with an axis triad at its corner
  const cell = niceCeil(extent / 12);
  const gx0 = Math.floor(lo[0] / cell) * cell, gx1 = Math.ceil(hi[0] / cell) * cell;
  const gz0 = Math.floor(lo[2] / cell) * cell, gz1 = Math.ceil(hi[2] / cell) * cell;
  const gridPts = [];
  for (let x = gx0; x <= gx1 + cell / 2; x += cell) gridPts.push(x, lo[1], gz0, x, lo[1], gz1);
  for (let z = gz0; z <= gz1 + cell / 2; z += cell) gridPts.push(gx0, lo[1], z, gx1, lo[1], z);
  const gridGeo = new THREE.BufferGeometry();
  gridGeo.setAttribute('position', new THREE.Float32BufferAttribute(gridPts, 3));
  scene.add(new THREE.LineSegments(gridGeo, new THREE.LineBasicMaterial({ color: 0x343a46 })));
  // the axis triad at the low corner of the bounding box, next to the data
  const axisOrigin = new THREE.Vector3(lo[0], lo[1], lo[2]);
  const axisLen = cell;
  const axisLabels = [];
  for (const [k, name] of [[0, 'n1'], [1, 'n2 (up)'], [2, 'n3']]) {
    const end = axisOrigin.clone();
    end.setComponent(k, end.getComponent(k) + axisLen);
    const g = new THREE.BufferGeometry().setFromPoints([axisOrigin, end]);
    scene.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color: 0x9aa1ad })));
    axisLabels.push([end, name]);
  }
  $('status-line').insertAdjacentHTML('beforebegin', `<div class="grid-note">grid: ${nice(cell)} m squares at n2 = ${nice(lo[1])} m; axes ${nice(axisLen)} m long</div>`);

  // per run: tracks (all, dim; travelled, bright), markers and the cable
  const markerR = extent * 0.006;
  const cableMat = new LineMaterial({ vertexColors: true, linewidth: CABLE_WIDTH_PX, worldUnits: false });
  cableMat.resolution.set(viewW(), viewH());
  for (const r of runs) {
    const mk = (xyz, color, opacity) => {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
      const line = new THREE.Line(g, new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity }));
      scene.add(line);
      return line;
    };
    r.cTrackAll = mk(r.cXyz, C_TRACK, 0.3);
    r.pTrackAll = mk(r.pXyz, P_TRACK, 0.3);
    r.cTrackDone = mk(r.cXyz, C_TRACK, 1);
    r.pTrackDone = mk(r.pXyz, P_TRACK, 1);
    r.cMarker = new THREE.Mesh(new THREE.SphereGeometry(markerR, 20, 12), new THREE.MeshBasicMaterial({ color: 0xffffff }));
    r.pMarker = new THREE.Mesh(new THREE.ConeGeometry(markerR, markerR * 2.5, 16), new THREE.MeshBasicMaterial({ color: 0xffffff }));
    scene.add(r.cMarker, r.pMarker);
    r.cable = new LineSegments2(new LineSegmentsGeometry(), cableMat);
    r.cable.frustumCulled = false;
    scene.add(r.cable);
    r.shownFrame = -2;
  }

  // the run chooser (compare pages)
  if (runs.length > 1) {
    for (const r of runs) {
      const id = `run-${r.index}`;
      $('runs').insertAdjacentHTML('beforeend', `<label><input type="checkbox" id="${id}" checked> ${escapeHtml(r.label)} — ${r.status}</label>`);
      $(id).addEventListener('change', (e) => { r.visible = e.target.checked; r.shownFrame = -2; render(); });
    }
  } else if (runs.length === 1) {
    const r = runs[0];
    $('runs').textContent = `status ${r.status} · T̄ = ${nice(r.tension_limit_n)} N · container ${nice(r.container_m)} m`;
  }
  const notes = [];
  for (const r of runs) {
    const who = runs.length > 1 ? `${r.label}: ` : '';
    if (r.status !== 'ok') notes.push(`${who}the run failed at ${fmt(r.end_s)} s: ${r.reason}`);
    if (!r.frameT.length) notes.push(`${who}no cable frames were recorded (a GPU run records none): tracks, events and tensions only`);
  }
  $('status-line').textContent = notes.join(' · ');

  // legend
  $('colorbar').style.background = `linear-gradient(to right, ${COLORMAP.map(([u, c]) => `rgb(${c.join(',')}) ${u * 100}%`).join(', ')})`;
  const drawTicks = () => {
    $('colorbar-ticks').innerHTML = [0, 0.25, 0.5, 0.75, 1]
      .map((u) => `<span style="left:${u * 100}%">${u === 1 ? '≥ ' : ''}${nice(u * scaleMax)}</span>`).join('');
  };
  drawTicks();
  $('scale').addEventListener('change', (e) => {
    scaleMax = scales.find((s) => s[0] === e.target.value)[2];
    drawTicks();
    for (const r of runs) r.shownFrame = -2;
    drawSeries();
    render();
  });

  // events
  const listed = [];
  const counts = {};
  for (const r of runs) for (const e of r.events) {
    if (LINK_EVENTS[e.kind]) (counts[e.kind] ??= []).push(e.t_s);
    else listed.push({ ...e, run: r });
  }
  listed.sort((a, b) => a.t_s - b.t_s);
  $('event-list').innerHTML = listed.length ? listed.map((e, i) =>
    `<li data-i="${i}"><span class="t">${fmt(e.t_s, 4)} s</span>${runs.length > 1 ? escapeHtml(e.run.label) + ': ' : ''}${EVENT_NAMES[e.kind] || e.kind}</li>`).join('')
    : '<li>no events besides link releases</li>';
  for (const li of $('event-list').querySelectorAll('li[data-i]'))
    li.addEventListener('click', () => { pause(); setTime(listed[Number(li.dataset.i)].t_s + 1e-9); });
  for (const k of Object.keys(counts)) counts[k].sort((a, b) => a - b);

  // labels over the canvas
  const labelDiv = (text, cls) => {
    const d = document.createElement('div');
    d.textContent = text;
    if (cls) d.className = cls;
    $('labels').appendChild(d);
    return d;
  };
  const axisDivs = axisLabels.map(([p, name]) => [p, labelDiv(name, 'axis')]);
  // runs on the same trajectories (compare's usual case) share one pair of platform labels
  const sameArray = (a, b) => a.length === b.length && a.every((v, i) => v === b[i]);
  for (const r of runs) r.sharesTracks = r.index > 0 && sameArray(r.cXyz, runs[0].cXyz) && sameArray(r.pXyz, runs[0].pXyz);
  for (const r of runs) {
    const who = runs.length > 1 && !runs.every((q) => q.index === 0 || q.sharesTracks) ? ` (${r.label})` : '';
    r.cLabel = labelDiv(r.sharesTracks ? '' : `Ĉ${who}`);
    r.pLabel = labelDiv(r.sharesTracks ? '' : `P̄${who}`);
    // several runs: each cable named along its length
    r.cableLabel = runs.length > 1 ? labelDiv(r.label) : null;
  }
  const place = (div, p) => {
    const v = new THREE.Vector3(p[0], p[1], p[2]).project(camera);
    const ok = v.z > -1 && v.z < 1 && Math.abs(v.x) < 1.05 && Math.abs(v.y) < 1.05;
    div.style.display = ok ? '' : 'none';
    div.style.left = `${((v.x + 1) / 2) * viewW()}px`;
    div.style.top = `${((1 - v.y) / 2) * viewH()}px`;
  };

  // the tension series under the slider
  const seriesCanvas = $('series');
  function drawSeries() {
    const w = seriesCanvas.clientWidth, h = seriesCanvas.clientHeight;
    const dpr = window.devicePixelRatio || 1;
    seriesCanvas.width = Math.max(1, Math.round(w * dpr));
    seriesCanvas.height = Math.max(1, Math.round(h * dpr));
    const g = seriesCanvas.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    const x = (t) => (tEnd > 0 ? (t / tEnd) * w : 0);
    const y = (v) => h - 2 - (Math.min(v, scaleMax) / scaleMax) * (h - 12);
    g.fillStyle = '#9aa1ad';
    g.font = '10px sans-serif';
    g.fillText(`tension (N), 0 to ${nice(scaleMax)}:  —— at Ĉ   - - - largest link`, 4, 9);
    for (const e of listed) {
      g.strokeStyle = e.kind === 'container_empty' ? '#ff6b6b' : '#f0a35e';
      g.beginPath(); g.moveTo(x(e.t_s), 10); g.lineTo(x(e.t_s), h); g.stroke();
    }
    for (const r of runs) {
      if (!r.visible) continue;
      const s = r.series;
      for (const [key, dash] of [['tension_c_n', []], ['max_tension_n', [3, 3]]]) {
        g.strokeStyle = '#e6e8ec';
        g.setLineDash(dash);
        g.beginPath();
        s.t_s.forEach((t, i) => { const v = s[key][i]; if (Number.isFinite(v)) (i ? g.lineTo(x(t), y(v)) : g.moveTo(x(t), y(v))); });
        g.stroke();
      }
      g.setLineDash([]);
    }
    g.fillStyle = '#c9b8ff';
    for (const r of runs) for (const ts of r.snapshot_times_s) g.fillRect(x(ts) - 1, h - 5, 2, 5);
    g.strokeStyle = '#ffffff';
    g.lineWidth = 2;
    g.beginPath(); g.moveTo(x(time), 0); g.lineTo(x(time), h); g.stroke();
    g.lineWidth = 1;
  }

  // time
  let time = 0, playing = false, lastTick = 0;
  const slider = $('slider');
  slider.max = String(tEnd);
  slider.step = String(tEnd / 4000 || 0.001);
  const frameIndex = (r, t) => lastAtOrBelow(r.frameT, t + 1e-9);

  const linear = new THREE.Color();
  function showFrame(r, fi) {
    if (fi === r.shownFrame) return;
    r.shownFrame = fi;
    const old = r.cable.geometry;
    const g = new LineSegmentsGeometry();
    if (fi >= 0 && r.visible) {
      const a = r.start[fi], b = r.start[fi + 1];
      const nSeg = Math.max(0, b - a - 1);
      const pos = new Float32Array(nSeg * 6), col = new Float32Array(nSeg * 6);
      for (let s = 0; s < nSeg; s++) {
        for (let k = 0; k < 3; k++) {
          pos[6 * s + k] = r.xyz[3 * (a + s) + k];
          pos[6 * s + 3 + k] = r.xyz[3 * (a + s + 1) + k];
        }
        // segment s is the link ending at point s + 1
        // the colour map is sRGB (as the legend's CSS); vertex colours are linear
        const [cr, cg, cb] = colorOf(r.tension[a + s + 1] / scaleMax);
        linear.setRGB(cr / 255, cg / 255, cb / 255, THREE.SRGBColorSpace);
        col.set([linear.r, linear.g, linear.b], 6 * s);
        col.set([linear.r, linear.g, linear.b], 6 * s + 3);
      }
      if (nSeg) { g.setPositions(pos); g.setColors(col); }
    }
    r.cable.geometry = g;
    old.dispose();
  }

  function updateNow() {
    const visible = runs.filter((r) => r.visible);
    const rows = [
      ['links', (r) => { const fi = frameIndex(r, time); return fi >= 0 ? String(r.start[fi + 1] - r.start[fi] - 1) : fmt(Math.round(interp(r.series.t_s, r.series.n_links, time)), 0); }],
      ['tension at Ĉ (N)', (r) => fmt(interp(r.series.t_s, r.series.tension_c_n, time))],
      ['largest link tension (N)', (r) => { const fi = frameIndex(r, time); if (fi < 0) return fmt(interp(r.series.t_s, r.series.max_tension_n, time)); let m = 0; for (let i = r.start[fi] + 1; i < r.start[fi + 1]; i++) m = Math.max(m, r.tension[i]); return fmt(m); }],
      ['paid out at C (m)', (r) => `${fmt(interp(r.series.t_s, r.series.payout_c_m, time), 2)} / ${fmt(r.container_m, 1)}`],
    ];
    let html = runs.length > 1 ? `<tr><td></td>${visible.map((r) => `<td class="v">${escapeHtml(r.label)}</td>`).join('')}</tr>` : '';
    for (const [name, f] of rows) html += `<tr><td>${name}</td>${visible.map((r) => `<td class="v">${f(r)}</td>`).join('')}</tr>`;
    $('now').innerHTML = html;
    const c = Object.entries(counts).map(([k, ts]) => `${LINK_EVENTS[k]}: ${lastAtOrBelow(ts, time + 1e-9) + 1} of ${ts.length}`);
    $('event-counts').innerHTML = c.join('<br>');
    for (const li of $('event-list').querySelectorAll('li[data-i]'))
      li.classList.toggle('past', listed[Number(li.dataset.i)].t_s <= time + 1e-9);
  }

  function render() {
    for (const r of runs) {
      const show = r.visible;
      for (const o of [r.cTrackAll, r.pTrackAll, r.cTrackDone, r.pTrackDone, r.cMarker, r.pMarker, r.cable]) o.visible = show;
      const k = lastAtOrBelow(r.trackT, time) + 1;
      r.cTrackDone.geometry.setDrawRange(0, Math.max(k, 1));
      r.pTrackDone.geometry.setDrawRange(0, Math.max(k, 1));
      const cp = trackPoint(r, r.cXyz, time), pp = trackPoint(r, r.pXyz, time);
      r.cMarker.position.set(...cp);
      r.pMarker.position.set(...pp);
      showFrame(r, show ? frameIndex(r, time) : -1);
      const shared = r.sharesTracks && runs[0].visible;
      r.cLabel.style.visibility = r.pLabel.style.visibility = show && !r.sharesTracks ? '' : 'hidden';
      for (const o of [r.cTrackAll, r.pTrackAll, r.cTrackDone, r.pTrackDone, r.cMarker, r.pMarker]) o.visible = show && !shared;
      place(r.cLabel, cp);
      place(r.pLabel, pp);
      if (r.cableLabel) {
        const fi = frameIndex(r, time);
        r.cableLabel.style.visibility = show && fi >= 0 ? '' : 'hidden';
        if (fi >= 0) {
          // run k of n at (k + 1)/(n + 1) of its points: the labels of cables side by side part
          const b = r.start[fi] + Math.floor(((r.index + 1) / (runs.length + 1)) * (r.start[fi + 1] - r.start[fi] - 1));
          place(r.cableLabel, [r.xyz[3 * b], r.xyz[3 * b + 1], r.xyz[3 * b + 2]]);
        }
      }
    }
    for (const [p, d] of axisDivs) place(d, [p.x, p.y, p.z]);
    renderer.render(scene, camera);
    $('time').textContent = `t = ${time.toFixed(3)} s`;
    $('time-end').textContent = `of ${fmt(tEnd)} s`;
    slider.value = String(time);
    updateNow();
    drawSeries();
    writeProbe();
  }

  function writeProbe() {
    const rect = (el) => { const b = el.getBoundingClientRect(); return [b.left, b.top, b.right, b.bottom]; };
    const vp = camera.projectionMatrix.clone().multiply(camera.matrixWorldInverse);
    $('replay-probe').textContent = JSON.stringify({
      ready: true,
      errors,
      t_s: time,
      width: viewW(),
      height: viewH(),
      view_projection: vp.elements,
      colormap: COLORMAP.map((s) => s[1]),
      scale_max_n: scaleMax,
      cable_width_px: CABLE_WIDTH_PX,
      occluders: [...document.querySelectorAll('.panel, #labels div')].filter((e) => e.offsetParent !== null || e.style.display !== 'none').map(rect),
      markers: runs.flatMap((r) => [r.cMarker.position.toArray(), r.pMarker.position.toArray()]),
      marker_radius_m: markerR,
      runs: runs.map((r) => { const fi = frameIndex(r, time); return { label: r.label, frame_t_s: fi >= 0 ? r.frameT[fi] : null, frames: r.frameT.length }; }),
    });
    document.body.dataset.replay = 'ready';
  }

  const setTime = (t) => { time = Math.min(tEnd, Math.max(0, t)); render(); };
  const pause = () => { playing = false; $('play').textContent = '▶'; };
  const tick = (now) => {
    if (!playing) return;
    const dt = lastTick ? (now - lastTick) / 1000 : 0;
    lastTick = now;
    const t = time + dt * Number($('speed').value);
    if (t >= tEnd) { setTime(tEnd); pause(); return; }
    setTime(t);
    requestAnimationFrame(tick);
  };
  const play = () => {
    if (time >= tEnd) time = 0;
    playing = true; lastTick = 0; $('play').textContent = '⏸';
    requestAnimationFrame(tick);
  };
  const step = (dir) => {
    pause();
    const r = runs.find((q) => q.visible && q.frameT.length);
    if (!r) return;
    const fi = frameIndex(r, time);
    const j = Math.max(0, Math.min(r.frameT.length - 1, fi + dir));
    setTime(r.frameT[j]);
  };
  $('play').addEventListener('click', () => (playing ? pause() : play()));
  $('step-back').addEventListener('click', () => step(-1));
  $('step-fwd').addEventListener('click', () => step(1));
  slider.addEventListener('input', () => { pause(); setTime(Number(slider.value)); });
  // a click on the tension series goes to that time
  seriesCanvas.style.cursor = 'pointer';
  seriesCanvas.addEventListener('click', (e) => {
    const b = seriesCanvas.getBoundingClientRect();
    pause();
    setTime(((e.clientX - b.left) / b.width) * tEnd);
  });
  for (const v of Object.keys(views)) $(`view-${v}`).addEventListener('click', () => setView(v));
  addEventListener('keydown', (e) => {
    if (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT' && e.target.type !== 'range') return;
    if (e.code === 'Space') { e.preventDefault(); playing ? pause() : play(); }
    else if (e.code === 'ArrowLeft') { e.preventDefault(); step(-1); }
    else if (e.code === 'ArrowRight') { e.preventDefault(); step(1); }
  });
  controls.addEventListener('change', () => render());
  addEventListener('resize', () => {
    renderer.setSize(viewW(), viewH());
    camera.aspect = viewW() / viewH();
    camera.updateProjectionMatrix();
    cableMat.resolution.set(viewW(), viewH());
    render();
  });

  // #t=1.5 (or ?t=1.5) sets the time; view=top|side|reset the camera
  const applyLocation = () => {
    const params = new URLSearchParams(location.hash.slice(1) || location.search.slice(1));
    const v = params.get('view');
    setView(v && views[v] ? v : 'reset');
    const t = Number(params.get('t'));
    if (params.has('t') && Number.isFinite(t)) { pause(); setTime(t); }
  };
  addEventListener('hashchange', applyLocation);
  applyLocation();
}

function escapeHtml(s) {
  return String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
}

main().catch((e) => {
  errors.push(`error: ${e && e.stack ? e.stack : e}`);
  $('replay-probe').textContent = JSON.stringify({ ready: false, errors });
  document.body.dataset.replay = 'failed';
  $('status-line').textContent = `the replay could not start: ${e}`;
});
