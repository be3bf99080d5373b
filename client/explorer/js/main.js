// The explorer page: wires the sample set (manifest.js, loader.js), the GPU
// recolouring (renderer.js), the sphere of views (sphere.js), the transfer
// widget, the keyframe list and the job XML, and the farm (farm.js).
// The set is read from ./set/ (farm-client view serves it there), or from the
// folder given as ?set=URL/.
// window.explorer exposes the page's state to the browser tests
// (tests/explorer/); nothing else uses it.

import { loadManifest } from './manifest.js';
import { StripLoader } from './loader.js';
import { Renderer } from './renderer.js';
import { dragCamera, nearestView, blendedViews, clampZenith, wrap360, angularDistance } from './sphere.js';
import { TransferWidget } from './transfer.js';
import { KeyframeList } from './keyframes.js';
import { jobXml, parseJobXml, checkVideo, timingSeconds, num } from './job-xml.js';
import * as farm from './farm.js';

const $ = (id) => document.getElementById(id);

function showMessage(text) {
  const m = $('message');
  m.textContent = text;
  m.hidden = !text;
}

function download(name, text, type) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

async function start() {
  const params = new URLSearchParams(location.search);
  const base = (params.get('set') || 'set/').replace(/\/?$/, '/');
  let manifest;
  try {
    manifest = await loadManifest(base + 'manifest.json');
  } catch (e) {
    showMessage(`${e.message}\nfarm-client view DIR serves a sample set (a folder with manifest.json) with this page.`);
    return;
  }
  $('set-name').textContent = `${manifest.job} · ${manifest.dataset?.name || manifest.dataset?.source || ''} · ` +
    `${manifest.views.length} views in ${manifest.rings.length} rings · ${manifest.timesteps.length} time steps · ${manifest.curves} subranges`;

  const canvas = $('view');
  const renderer = new Renderer(canvas, manifest);
  const loader = new StripLoader(manifest, base);
  const transfer = new TransferWidget($('curves'), $('transfer-plot'), manifest);
  const keyframes = new KeyframeList($('keyframes'), $('keyframe-count'));
  const middle = manifest.rings[Math.floor(manifest.rings.length / 2)];
  const camera = { azimuth: middle.azimuths[0], zenith: middle.zenith, zoom: 1, roll: 0, slot: 0 };
  let extra = { effects: {}, extra: [] };  // what an imported job had that the page does not edit
  if (!manifest.depth) $('depth-order-label').hidden = true;
  $('no-depth-note').hidden = manifest.depth;
  $('depth-order').checked = manifest.depth;

  // --- time steps -------------------------------------------------------
  const slider = $('time');
  slider.max = String(manifest.timesteps.length - 1);
  const cells = manifest.timesteps.map(() => $('time-cells').appendChild(document.createElement('span')));
  const decoding = new Map();
  async function ensureUploaded(slot) {
    if (renderer.has(slot) || !loader.ready(slot)) return renderer.has(slot);
    if (!decoding.has(slot)) {
      decoding.set(slot, loader.decode(slot).then((d) => renderer.upload(slot, d)).catch((e) => showMessage(e.message))
        .finally(() => decoding.delete(slot)));
    }
    await decoding.get(slot);
    return renderer.has(slot);
  }
  loader.addEventListener('slot', (e) => {
    const { slot, state, error } = e.detail;
    cells[slot].dataset.state = state;
    cells[slot].title = `time step ${manifest.timesteps[slot]}: ${state}${error ? ' (' + error + ')' : ''}`;
    if (state === 'failed') showMessage(`time step ${manifest.timesteps[slot]}: ${error}`);
    if (slot === camera.slot) draw();
    updateStatus();
  });

  // --- drawing ----------------------------------------------------------
  let current = { ring: 0, view: 0 };
  let frameRequested = false;
  function draw() {
    if (frameRequested) return;
    frameRequested = true;
    requestAnimationFrame(async () => {
      frameRequested = false;
      const shown = await ensureUploaded(camera.slot);
      current = nearestView(manifest.rings, camera.azimuth, camera.zenith);
      const views = $('blend-views').checked
        ? blendedViews(manifest.rings, camera.azimuth, camera.zenith).map((v) => ({ index: manifest.rings[v.ring].first + v.view, weight: v.weight }))
        : [{ index: manifest.rings[current.ring].first + current.view, weight: 1 }];
      renderer.draw({ slot: camera.slot, views, ranges: transfer.values(), depthOrder: $('depth-order').checked, zoom: camera.zoom, roll: camera.roll });
      $('loading').hidden = shown;
      $('loading').textContent = shown ? '' : `time step ${manifest.timesteps[camera.slot]} is loading…`;
      updateStatus();
      window.explorer.frames++;
    });
  }
  // The camera of the picture on screen (what a keyframe stores): the sampled
  // view shown, or with blending the blend's (the free camera, its zenith
  // within the rings'); zoom and roll act on the picture as on the farm's camera.
  function shownCamera() {
    if (!$('blend-views').checked) {
      const ring = manifest.rings[current.ring];
      return { azimuth: ring.azimuths[current.view], zenith: ring.zenith };
    }
    const z = manifest.rings.map((r) => r.zenith);
    return { azimuth: camera.azimuth, zenith: Math.min(Math.max(...z), Math.max(Math.min(...z), camera.zenith)) };
  }
  function updateStatus() {
    const ring = manifest.rings[current.ring];
    const s = shownCamera();
    const off = angularDistance(s.azimuth, camera.azimuth) > 0.05 || Math.abs(s.zenith - camera.zenith) > 0.05;
    $('view-status').dataset.offView = off ? 'true' : 'false';
    $('view-status').textContent =
      `view: ring ${ring.index} (zenith ${num(ring.zenith, 1)}°), view ${current.view} (azimuth ${num(ring.azimuths[current.view], 1)}°)\n` +
      `camera: azimuth ${num(camera.azimuth, 1)}°, zenith ${num(camera.zenith, 1)}°, zoom ×${camera.zoom.toFixed(2)}, roll ${num(camera.roll, 0)}°\n` +
      (off ? `shown: azimuth ${num(s.azimuth, 1)}°, zenith ${num(s.zenith, 1)}° (a keyframe takes the shown view)\n` : '') +
      `time step ${manifest.timesteps[camera.slot]} (${camera.slot + 1} of ${manifest.timesteps.length}; ${loader.readyCount()} loaded)`;
    $('time-label').textContent = `time step ${manifest.timesteps[camera.slot]}`;
    cells.forEach((c, i) => (i === camera.slot ? (c.dataset.current = '') : delete c.dataset.current));
  }
  function setSlot(slot) {
    camera.slot = Math.max(0, Math.min(manifest.timesteps.length - 1, slot));
    slider.value = String(camera.slot);
    loader.prefer(camera.slot);
    draw();
  }
  function setZoom(z) {
    camera.zoom = Math.max(0.1, Math.min(10, z));
    $('zoom').value = camera.zoom.toFixed(2);
    draw();
  }
  slider.addEventListener('input', () => setSlot(Number(slider.value)));
  let playing = null;
  $('play').addEventListener('click', () => {
    if (playing) {
      clearInterval(playing);
      playing = null;
      $('play').textContent = '▶';
      return;
    }
    $('play').textContent = '⏸';
    playing = setInterval(() => {
      // Only loaded steps play: the next one that has arrived.
      for (let k = 1; k <= manifest.timesteps.length; ++k) {
        const s = (camera.slot + k) % manifest.timesteps.length;
        if (loader.ready(s)) return setSlot(s);
      }
    }, 1000 / Number($('play-speed').value));
  });
  $('play-speed').addEventListener('change', () => {
    if (playing) {
      $('play').click();
      $('play').click();
    }
  });

  // --- the mouse: drag to turn, wheel or pinch to zoom ---------------------
  const pointers = new Map();
  let dragStart = null, pinchStart = null;
  canvas.addEventListener('pointerdown', (e) => {
    try {
      canvas.setPointerCapture(e.pointerId);
    } catch {
      // a pointer the browser does not track (synthetic): no capture, the rest works
    }
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
    if (pointers.size === 1) dragStart = { x: e.clientX, y: e.clientY, azimuth: camera.azimuth, zenith: camera.zenith };
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      pinchStart = { distance: Math.hypot(a.x - b.x, a.y - b.y), zoom: camera.zoom };
      dragStart = null;
    }
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!pointers.has(e.pointerId)) return;
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
    if (pointers.size === 2 && pinchStart) {
      const [a, b] = [...pointers.values()];
      setZoom(pinchStart.zoom * Math.hypot(a.x - b.x, a.y - b.y) / Math.max(1, pinchStart.distance));
    } else if (dragStart) {
      Object.assign(camera, dragCamera(dragStart, e.clientX - dragStart.x, e.clientY - dragStart.y, canvas.clientHeight));
      draw();
    }
  });
  const release = (e) => {
    pointers.delete(e.pointerId);
    if (pointers.size < 2) pinchStart = null;
    if (pointers.size === 0) dragStart = null;
  };
  canvas.addEventListener('pointerup', release);
  canvas.addEventListener('pointercancel', release);
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    setZoom(camera.zoom * Math.exp(-e.deltaY * 0.0015));
  }, { passive: false });
  canvas.addEventListener('keydown', (e) => {
    const step = { ArrowLeft: [5, 0], ArrowRight: [-5, 0], ArrowUp: [0, -5], ArrowDown: [0, 5] }[e.key];
    if (!step) return;
    e.preventDefault();
    camera.azimuth = wrap360(camera.azimuth + step[0]);
    camera.zenith = clampZenith(camera.zenith + step[1]);
    draw();
  });
  $('zoom').addEventListener('input', () => setZoom(Number($('zoom').value) || 1));
  $('roll').addEventListener('input', () => {
    camera.roll = Math.max(-180, Math.min(180, Number($('roll').value) || 0));
    draw();
  });
  $('reset-view').addEventListener('click', () => {
    Object.assign(camera, { azimuth: middle.azimuths[0], zenith: middle.zenith, roll: 0 });
    $('roll').value = '0';
    setZoom(1);
  });
  for (const id of ['blend-views', 'depth-order']) $(id).addEventListener('change', draw);
  transfer.addEventListener('change', draw);
  window.addEventListener('resize', draw);

  // --- keyframes ----------------------------------------------------------
  async function thumbnail() {
    await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));  // the frame drawn
    const t = document.createElement('canvas');
    t.width = 96;
    t.height = Math.round(96 * canvas.height / Math.max(1, canvas.width));
    t.getContext('2d').drawImage(canvas, 0, 0, t.width, t.height);
    return t.toDataURL('image/jpeg', 0.8);
  }
  function keyframeOfView() {
    return { ...shownCamera(), zoom: camera.zoom, roll: camera.roll, time: manifest.timesteps[camera.slot],
             ranges: transfer.values() };
  }
  function showKeyframe(k) {
    Object.assign(camera, { azimuth: wrap360(k.azimuth), zenith: clampZenith(k.zenith), roll: k.roll });
    $('roll').value = String(k.roll);
    let slot = 0;  // the loaded step nearest the keyframe's time
    manifest.timesteps.forEach((t, i) => { if (Math.abs(t - k.time) < Math.abs(manifest.timesteps[slot] - k.time)) slot = i; });
    transfer.setAll(k.ranges);
    setZoom(k.zoom);
    setSlot(slot);
  }
  $('add-keyframe').addEventListener('click', async () => {
    draw();
    const k = { ...keyframeOfView(), hold: 0, transition: null, interpolation: 'smooth', annotation: '' };
    k.thumbnail = await thumbnail();
    keyframes.add(k);
  });
  keyframes.addEventListener('goto', (e) => showKeyframe(keyframes.keyframes[e.detail]));
  keyframes.addEventListener('set-from-view', async (e) => {
    keyframes.update(e.detail, { ...keyframeOfView(), thumbnail: await thumbnail() });
  });
  keyframes.addEventListener('change', videoChanged);

  // --- video settings and the job XML -------------------------------------
  function video() {
    return { width: Number($('video-width').value), height: Number($('video-height').value), fps: Number($('video-fps').value),
             duration: Number($('video-duration').value), bitrate: $('video-bitrate').value.trim() };
  }
  function videoChanged() {
    if ($('duration-from-timing').checked) {
      const t = timingSeconds(keyframes.keyframes);
      if (t !== null && t > 0) $('video-duration').value = String(t);
    }
    const problems = checkVideo(video());
    if (keyframes.keyframes.length < 1) problems.push('add at least one keyframe');
    $('video-problems').textContent = problems.join('; ');
    return problems;
  }
  for (const id of ['video-width', 'video-height', 'video-fps', 'video-duration', 'video-bitrate', 'duration-from-timing'])
    $(id).addEventListener('input', videoChanged);
  function currentJobXml() {
    return jobXml({ name: $('video-name').value.trim() || 'explorer-video', video: video(), timeBlend: $('time-blend').checked,
                    keyframes: keyframes.keyframes, ...extra }, manifest);
  }
  function fileName() {
    return ($('video-name').value.trim() || 'explorer-video').replace(/[^A-Za-z0-9._-]+/g, '_') + '.xml';
  }
  function exportJob() {
    const problems = videoChanged();
    if (problems.length) {
      showMessage(`the job is not ready: ${problems.join('; ')}`);
      return null;
    }
    showMessage('');
    const xml = currentJobXml();
    download(fileName(), xml, 'application/xml');
    return xml;
  }
  $('export-job').addEventListener('click', exportJob);
  $('save-offline').addEventListener('click', exportJob);
  $('import-job').addEventListener('change', async () => {
    const file = $('import-job').files[0];
    if (!file) return;
    try {
      const s = parseJobXml(await file.text(), manifest);
      $('video-name').value = s.name;
      $('video-width').value = s.video.width;
      $('video-height').value = s.video.height;
      $('video-fps').value = s.video.fps;
      $('video-duration').value = s.video.duration;
      $('video-bitrate').value = s.video.bitrate;
      $('time-blend').checked = s.timeBlend;
      extra = { effects: s.effects, extra: s.extra };
      keyframes.replaceAll(s.keyframes);
      for (let i = 0; i < s.keyframes.length; ++i) {  // thumbnails: each keyframe shown once
        showKeyframe(s.keyframes[i]);
        await ensureUploaded(camera.slot);
        draw();
        s.keyframes[i].thumbnail = await thumbnail();
      }
      keyframes.render();
      showMessage(s.warnings.join('\n'));
    } catch (e) {
      showMessage(`${file.name}: ${e.message}`);
    }
    $('import-job').value = '';
  });

  // --- the farm -------------------------------------------------------------
  async function checkFarm() {
    const s = await farm.farmStatus();
    const badge = $('farm-status');
    badge.dataset.state = s.reachable ? 'reachable' : s.configured === false ? 'unconfigured' : 'unreachable';
    badge.textContent = s.reachable ? `farm: ${s.server}` : 'farm: offline';
    badge.title = s.message || '';
    return s;
  }
  function offline(message) {
    $('farm-offline').hidden = false;
    $('farm-offline-text').textContent = `${message} Save the job XML and send it later (farm-client submit FILE).`;
  }
  $('submit-job').addEventListener('click', async () => {
    const problems = videoChanged();
    if (problems.length) return showMessage(`the job is not ready: ${problems.join('; ')}`);
    showMessage('');
    $('farm-offline').hidden = true;
    const status = await checkFarm();
    if (!status.reachable) return offline(`The farm cannot be reached: ${status.message || 'no answer'}.`);
    const r = await farm.submitJob(currentJobXml(), fileName());
    if (r.error) {
      if (r.status === 0 || r.status === 502 || r.status === 504) return offline(`The farm cannot be reached: ${r.error}.`);
      return showMessage(`the farm refused the job: ${r.error}`);
    }
    $('job-progress').hidden = false;
    $('result').hidden = true;
    $('job-id').textContent = `job ${r.jobId}`;
    try {
      const last = await farm.watchJob(r.jobId, (p) => {
        $('job-stage').textContent = `${p.state}${p.stage ? ' · ' + p.stage : ''}`;
        $('job-bar').value = p.total > 0 ? p.done / p.total : 0;
        $('job-progress-text').textContent = `${p.done}/${p.total} ${p.unit || ''}${p.eta > 0 ? ', ETA ' + Math.round(p.eta) + ' s' : ''}`;
      });
      if (last.state !== 'done') return showMessage(`job ${r.jobId} ${last.state}${last.error ? ': ' + last.error : ''}`);
      $('job-stage').textContent = 'done · fetching the video';
      const f = await farm.fetchResult(r.jobId);
      if (f.error) return showMessage(`fetching job ${r.jobId}: ${f.error}`);
      $('job-stage').textContent = `done · fetched ${f.file} (${f.bytes} bytes)`;
      $('result').hidden = false;
      $('result-video').src = f.url;
      $('result-link').href = f.url;
      $('result-link').download = f.file;
    } catch (e) {
      offline(`Watching job ${r.jobId} failed: ${e.message}.`);
    }
  });

  window.explorer = { manifest, camera, keyframes, transfer, loader, renderer, frames: 0, current: () => current, shownCamera,
                      setSlot, setZoom, draw, jobXml: currentJobXml, showKeyframe, checkFarm };
  setSlot(0);
  loader.start(0);
  videoChanged();
  checkFarm();
  canvas.focus();
}

start().catch((e) => showMessage(`the page failed to start: ${e.stack || e.message}`));
