// The explorer page: wires the sample set (manifest.js, loader.js), the GPU
// recolouring (renderer.js), the sphere of views (sphere.js), the transfer
// widget with the data's own terms (transfer.js, context.js), the keyframe
// list, its path preview and the job XML, the farm (farm.js), and the farm's
// render of the view on screen (render-view.js).
// The set is read from ./set/ (farm-client view serves it there), or from the
// folder given as ?set=URL/.
// window.explorer exposes the page's state to the browser tests
// (tests/explorer/); nothing else uses it.

import { loadManifest } from './manifest.js';
import { StripLoader } from './loader.js';
import { Renderer } from './renderer.js';
import { dragCamera, nearestView, blendedViews, clampZenith, wrap360, angularDistance } from './sphere.js';
import { TransferWidget } from './transfer.js';
import { KeyframeList, sameView } from './keyframes.js';
import { jobXml, parseJobXml, checkVideo, timingSeconds, num } from './job-xml.js';
import { annotationTimes, nearestStep } from './animation.js';
import { DataContext } from './context.js';
import { keepStageFitted } from './layout.js';
import { Problems } from './problems.js';
import { WorkStore } from './storage.js';
import { PathPreview } from './path-preview.js';
import { exportNotice, offlineNotice } from './notices.js';
import * as farm from './farm.js';
import { RenderView } from './render-view.js';

const $ = (id) => document.getElementById(id);
const READABLE_SECONDS = 1;  // an annotation shown for less cannot be read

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

// The copy buttons beside each box of commands, and the notes' close buttons.
function wireCopyButtons() {
  for (const b of document.querySelectorAll('.note button.dismiss')) b.addEventListener('click', () => (b.parentElement.hidden = true));
  for (const b of document.querySelectorAll('button.copy')) {
    b.addEventListener('click', async () => {
      const text = $(b.dataset.copy).textContent;
      try {
        await navigator.clipboard.writeText(text);
        b.textContent = 'copied';
      } catch {
        getSelection().selectAllChildren($(b.dataset.copy));  // then Ctrl-C
        b.textContent = 'selected';
      }
      setTimeout(() => (b.textContent = 'copy'), 1500);
    });
  }
}

async function start() {
  const fitStage = keepStageFitted();
  wireCopyButtons();
  const params = new URLSearchParams(location.search);
  const base = (params.get('set') || 'set/').replace(/\/?$/, '/');
  let manifest;
  try {
    manifest = await loadManifest(base + 'manifest.json');
  } catch (e) {
    showMessage(`${e.message}\nfarm-client view DIR serves a sample set (a folder with manifest.json) with this page.`);
    fitStage();
    return;
  }
  const context = new DataContext(manifest);
  $('set-name').textContent = manifest.job;
  $('set-info').title = `sample set of job ${manifest.job}: ${manifest.dataset?.name || manifest.dataset?.source || ''}, ` +
    `${manifest.views.length} views in ${manifest.rings.length} rings, ${manifest.timesteps.length} time steps, ${manifest.curves} subranges`;
  $('data-context').innerHTML = context.summary();
  $('transfer-variable').textContent = `opacity over ${context.variableLabel()}`;

  const canvas = $('view');
  const renderer = new Renderer(canvas, manifest);
  const loader = new StripLoader(manifest, base);
  const transfer = new TransferWidget($('curves'), $('transfer-plot'), manifest, context);
  const keyframes = new KeyframeList($('keyframes'), $('keyframe-count'), context);
  const problems = new Problems()
    .mark('video-size', $('video-width'), $('video-height')).mark('video-fps', $('video-fps'))
    .mark('video-duration', $('video-duration')).mark('video-bitrate', $('video-bitrate'));
  const store = new WorkStore(manifest, (error) => problems.set('storage', error));
  const preview = new PathPreview();
  const middle = manifest.rings[Math.floor(manifest.rings.length / 2)];
  const camera = { azimuth: middle.azimuths[0], zenith: middle.zenith, zoom: 1, roll: 0, slot: 0 };
  let extra = { effects: {}, extra: [] };  // what an imported job had that the page does not edit
  let exportTried = false;                 // the keyframe problem is a hint until the job is asked for
  if (!manifest.depth) $('depth-order-label').hidden = true;
  $('no-depth-note').hidden = manifest.depth;
  $('depth-order').checked = manifest.depth;

  // --- time steps -------------------------------------------------------
  const slider = $('time');
  slider.max = String(manifest.timesteps.length - 1);
  if (manifest.timesteps.length === 1) {  // a single step: nothing to play
    $('play').disabled = slider.disabled = $('play-speed').disabled = true;
    $('play').title = 'this set has one time step';
  }
  // Step i's cell is centred where the slider's thumb stands for step i.
  const n = manifest.timesteps.length;
  const cells = manifest.timesteps.map((t, i) => {
    const c = $('time-cells').appendChild(document.createElement('span'));
    if (n === 1) Object.assign(c.style, { left: '0', right: '0' });
    else {
      const at = (f) => `calc(var(--thumb) / 2 + (100% - var(--thumb)) * ${f})`;
      c.style.left = i === 0 ? '0' : `calc(${at((i - 0.5) / (n - 1))} + 1px)`;
      c.style.right = i === n - 1 ? '0' : `calc(100% - ${at((i + 0.5) / (n - 1))} + 1px)`;
    }
    return c;
  });
  const failed = new Map();
  const showTimeProblem = () => problems.set('time', [...failed.values()].join('\n'));
  const decoding = new Map();
  async function ensureUploaded(slot) {
    if (renderer.has(slot) || !loader.ready(slot)) return renderer.has(slot);
    if (!decoding.has(slot)) {
      decoding.set(slot, loader.decode(slot).then((d) => renderer.upload(slot, d)).catch((e) => {
        failed.set(slot, `time step ${manifest.timesteps[slot]} cannot be shown: ${e.message}`);
        showTimeProblem();
      }).finally(() => decoding.delete(slot)));
    }
    await decoding.get(slot);
    return renderer.has(slot);
  }
  loader.addEventListener('slot', (e) => {
    const { slot, state, error } = e.detail;
    cells[slot].dataset.state = state;
    cells[slot].title = `${context.stepText(manifest.timesteps[slot])}: ${state}${error ? ' (' + error + ')' : ''}`;
    if (state === 'failed') failed.set(slot, `time step ${manifest.timesteps[slot]} did not load: ${error} (choose it again to retry)`);
    else failed.delete(slot);
    showTimeProblem();
    if (slot === shownView().slot) draw();
    updateStatus();
  });

  // --- drawing ----------------------------------------------------------
  // What the image shows: the user's camera and colours, or the path
  // preview's frame while it runs.
  let previewView = null;
  function shownView() {
    return previewView || { ...camera, ranges: transfer.values() };
  }
  let current = { ring: 0, view: 0 };
  let frameRequested = false;
  let renderView = null;  // render this view: told of every frame drawn
  function draw() {
    if (frameRequested) return;
    frameRequested = true;
    requestAnimationFrame(async () => {
      frameRequested = false;
      const v = shownView();
      const shown = await ensureUploaded(v.slot);
      current = nearestView(manifest.rings, v.azimuth, v.zenith);
      const views = $('blend-views').checked
        ? blendedViews(manifest.rings, v.azimuth, v.zenith).map((b) => ({ index: manifest.rings[b.ring].first + b.view, weight: b.weight }))
        : [{ index: manifest.rings[current.ring].first + current.view, weight: 1 }];
      renderer.draw({ slot: v.slot, views, ranges: v.ranges, depthOrder: $('depth-order').checked, zoom: v.zoom, roll: v.roll });
      $('loading').hidden = shown;
      $('loading').textContent = shown ? '' : `time step ${manifest.timesteps[v.slot]} is loading…`;
      updateStatus();
      if (renderView) renderView.viewChanged();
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
    const v = shownView();
    const ring = manifest.rings[current.ring];
    // A keyframe takes the view shown (shownCamera); say when the free camera is off it.
    const s = shownCamera();
    const off = !previewView && (angularDistance(s.azimuth, v.azimuth) > 0.05 || Math.abs(s.zenith - v.zenith) > 0.05);
    $('view-status').dataset.offView = off ? 'true' : 'false';
    const step = manifest.timesteps[v.slot];
    const time = context.timeText(step);
    $('view-status').textContent =
      (previewView ? `path preview: ${$('preview-label').textContent}\n` : '') +
      `view: ring ${ring.index} (zenith ${num(ring.zenith, 1)}°), view ${current.view} (azimuth ${num(ring.azimuths[current.view], 1)}°)\n` +
      `camera: azimuth ${num(v.azimuth, 1)}°, zenith ${num(v.zenith, 1)}°, zoom ×${v.zoom.toFixed(2)}, roll ${num(v.roll, 0)}°\n` +
      (off ? `shown: azimuth ${num(s.azimuth, 1)}°, zenith ${num(s.zenith, 1)}° (a keyframe takes the shown view)\n` : '') +
      `time step ${step}${time ? ', ' + time : ''} (${v.slot + 1} of ${manifest.timesteps.length}; ${loader.readyCount()} loaded)`;
    $('time-label').textContent = context.stepText(step);
    cells.forEach((c, i) => (i === v.slot ? (c.dataset.current = '') : delete c.dataset.current));
  }
  function setSlot(slot) {
    camera.slot = Math.max(0, Math.min(manifest.timesteps.length - 1, slot));
    slider.value = String(camera.slot);
    loader.prefer(camera.slot);
    loader.retry(camera.slot);
    draw();
  }
  function setZoom(z) {
    camera.zoom = Math.max(0.1, Math.min(10, z));
    $('zoom').value = camera.zoom.toFixed(2);
    draw();
  }
  // The set's slot nearest a (fractional) dataset time step.
  function slotOfTime(time) {
    let slot = 0;
    manifest.timesteps.forEach((t, i) => { if (Math.abs(t - time) < Math.abs(manifest.timesteps[slot] - time)) slot = i; });
    return slot;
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
    stopPreview();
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
    stopPreview();
    setZoom(camera.zoom * Math.exp(-e.deltaY * 0.0015));
  }, { passive: false });
  canvas.addEventListener('keydown', (e) => {
    const step = { ArrowLeft: [5, 0], ArrowRight: [-5, 0], ArrowUp: [0, -5], ArrowDown: [0, 5] }[e.key];
    if (!step) return;
    e.preventDefault();
    stopPreview();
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
  transfer.addEventListener('change', () => {
    stopPreview();  // the user's own colours again
    draw();
  });
  for (const id of ['zoom', 'roll', 'reset-view', 'time']) $(id).addEventListener('pointerdown', stopPreview);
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
    stopPreview();
    Object.assign(camera, { azimuth: wrap360(k.azimuth), zenith: clampZenith(k.zenith), roll: k.roll });
    $('roll').value = String(k.roll);
    transfer.setAll(k.ranges);
    setZoom(k.zoom);
    setSlot(slotOfTime(k.time));  // the loaded step nearest the keyframe's time
  }
  $('add-keyframe').addEventListener('click', async () => {
    stopPreview();
    draw();
    const k = { ...keyframeOfView(), hold: 0, transition: null, interpolation: 'smooth', annotation: '' };
    k.thumbnail = await thumbnail();
    keyframes.add(k);
  });
  keyframes.addEventListener('goto', (e) => showKeyframe(keyframes.keyframes[e.detail]));
  keyframes.addEventListener('set-from-view', async (e) => {
    keyframes.update(e.detail, { ...keyframeOfView(), thumbnail: await thumbnail(), thumbnailJob: undefined });
  });
  keyframes.addEventListener('change', () => {
    stopPreview();
    videoChanged();
  });

  // --- render this view ------------------------------------------------------
  renderView = new RenderView({
    manifest, problems, view: keyframeOfView, size: () => [canvas.width, canvas.height], job: () => extra,
    farmStatus: () => farmKnown, beforeRender: () => { stopPreview(); },
  });
  // Kept as the thumbnail of this view's keyframe, or of a new keyframe of it.
  renderView.addEventListener('keep', (e) => {
    const { view, thumbnail, jobId } = e.detail;
    const i = keyframes.keyframes.findIndex((k) => sameView(k, view));
    if (i >= 0) keyframes.update(i, { thumbnail, thumbnailJob: jobId });
    else keyframes.add({ ...view, hold: 0, transition: null, interpolation: 'smooth', annotation: '', thumbnail, thumbnailJob: jobId });
  });

  // --- video settings and the job XML -------------------------------------
  function video() {
    return { width: Number($('video-width').value), height: Number($('video-height').value), fps: Number($('video-fps').value),
             duration: Number($('video-duration').value), bitrate: $('video-bitrate').value.trim() };
  }
  // Checks everything a job needs and says what is wrong next to each control;
  // returns the problems (none: the job is ready).
  function videoChanged() {
    if ($('duration-from-timing').checked) {
      const t = timingSeconds(keyframes.keyframes);
      if (t !== null && t > 0) $('video-duration').value = String(t);
    }
    const v = video();
    const found = checkVideo(v);
    for (const field of ['size', 'fps', 'duration', 'bitrate'])
      problems.set(`video-${field}`, found.filter((p) => p.field === field).map((p) => p.text).join('; '));
    if (found.length) $('video-settings').open = true;  // the marked field in view (found: the video's problems only)
    $('video-summary').textContent = `${$('video-name').value.trim() || 'explorer-video'}: ${v.width}×${v.height}, ` +
      `${num(v.fps, 3)} fps, ${num(v.duration, 2)} s, ${v.bitrate}`;
    const none = keyframes.keyframes.length < 1;
    if (none) found.push({ field: 'keyframes', text: 'add at least one keyframe' });
    problems.set('keyframes', none && exportTried ? 'the video needs at least one keyframe: add one' : '');
    $('keyframe-hint').hidden = !none;
    $('preview-path').disabled = none || found.length > 0;
    keyframes.setWarnings(annotationWarnings(v, found.length === 0));
    if (!found.length) problems.set('job', '');
    else if (problems.text('job')) problems.set('job', notReady(found));
    saveWork();
    return found;
  }
  function notReady(found) {
    return `the job is not ready: ${found.map((p) => p.text).join('; ')} (see the marked fields)`;
  }
  // An annotation shown for under a second cannot be read.
  function annotationWarnings(v, valid) {
    const out = keyframes.keyframes.map(() => '');
    if (!valid) return out;
    for (const a of annotationTimes(keyframes.keyframes, v)) {
      const shown = a.end - a.start;
      if (shown >= READABLE_SECONDS) continue;
      const last = a.keyframe === keyframes.keyframes.length - 1;
      out[a.keyframe] = shown <= 0
        ? 'this annotation never shows: its keyframe gets no time in the video (a zero-length segment)'
        : `this annotation shows for only ${num(shown, 2)} s (${num(a.start, 2)} to ${num(a.end, 2)} s), too short to read: ` +
          (last ? 'give this keyframe a hold of a second or more' : 'give this keyframe a hold or a transition of a second or more');
    }
    return out;
  }
  for (const id of ['video-width', 'video-height', 'video-fps', 'video-duration', 'video-bitrate', 'duration-from-timing'])
    $(id).addEventListener('input', videoChanged);
  for (const id of ['video-name', 'time-blend']) $(id).addEventListener('input', videoChanged);
  function currentJobXml() {
    return jobXml({ name: $('video-name').value.trim() || 'explorer-video', video: video(), timeBlend: $('time-blend').checked,
                    keyframes: keyframes.keyframes, ...extra }, manifest);
  }
  function fileName() {
    return ($('video-name').value.trim() || 'explorer-video').replace(/[^A-Za-z0-9._-]+/g, '_') + '.xml';
  }
  // The problems that stop a job, said next to their controls and the button pressed.
  function readyOrSay() {
    exportTried = true;
    problems.set('job', '');
    const found = videoChanged();
    if (found.length) problems.set('job', notReady(found));
    return found.length === 0;
  }
  function exportJob() {
    $('export-note').hidden = true;
    if (!readyOrSay()) return null;
    const xml = currentJobXml();
    download(fileName(), xml, 'application/xml');
    const note = exportNotice(fileName(), { video: video(), keyframes: keyframes.keyframes }, manifest);
    $('export-text').textContent = note.text;
    $('export-commands').textContent = note.commands;
    $('export-note').hidden = false;
    return xml;
  }
  $('export-job').addEventListener('click', exportJob);
  $('save-offline').addEventListener('click', exportJob);
  $('import-job').addEventListener('change', async () => {
    const file = $('import-job').files[0];
    if (!file) return;
    stopPreview();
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
      saveWork();
      problems.set('import', s.warnings.length ? `${file.name}: ${s.warnings.join('\n')}` : '');
    } catch (e) {
      problems.set('import', `${file.name} was not imported: ${e.message}`);
    }
    $('import-job').value = '';
  });

  // --- keeping the work across reloads --------------------------------------
  let restoring = false;
  function work() {
    return {
      keyframes: keyframes.keyframes,
      video: { name: $('video-name').value, ...video(), bitrate: $('video-bitrate').value,
               fromTiming: $('duration-from-timing').checked, timeBlend: $('time-blend').checked },
      extra,
    };
  }
  function saveWork() {
    if (!restoring) store.saveSoon(work);
  }
  function restoreWork() {
    const w = store.load();
    if (!w) return;
    restoring = true;
    const v = w.video || {};
    for (const [id, key] of [['video-name', 'name'], ['video-width', 'width'], ['video-height', 'height'], ['video-fps', 'fps'],
                             ['video-duration', 'duration'], ['video-bitrate', 'bitrate']])
      if (v[key] !== undefined) $(id).value = v[key];
    $('duration-from-timing').checked = !!v.fromTiming;
    $('time-blend').checked = !!v.timeBlend;
    if (w.extra) extra = w.extra;
    if (Array.isArray(w.keyframes)) keyframes.replaceAll(w.keyframes.filter((k) => Array.isArray(k.ranges) && k.ranges.length === manifest.curves));
    restoring = false;
  }
  window.addEventListener('pagehide', () => store.flush(work));

  // --- the path preview -------------------------------------------------------
  let before = null;  // the user's view, given back when the preview stops
  function startPreview() {
    if (!readyOrSay()) return;
    before = { camera: { ...camera } };
    preview.load(keyframes.keyframes, video());
    $('preview-position').max = String(preview.frames.length - 1);
    $('preview-controls').hidden = false;  // in place of the time controls: the path drives the time
    $('time-controls').hidden = true;
    $('preview-path').textContent = '■ Stop preview';
    $('preview-path').setAttribute('aria-pressed', 'true');
    preview.play();
  }
  function stopPreview() {
    if (preview.active) preview.stop();
  }
  preview.addEventListener('frame', (e) => {
    const { index, frame, time, cue } = e.detail;
    previewView = { azimuth: frame.azimuth, zenith: frame.zenith, zoom: frame.zoom, roll: frame.roll,
                    slot: slotOfTime(nearestStep(frame.time, manifest.datasetTimesteps)),
                    ranges: frame.ranges.map((r) => ({ index: r.index, color: r.color, alpha: r.alpha })) };
    $('preview-position').value = String(index);
    $('preview-label').textContent = `${num(time, 2)} of ${num((preview.frames.length - 1) / preview.fps, 2)} s, frame ${index + 1} of ${preview.frames.length}`;
    $('subtitle').textContent = cue;
    $('subtitle').hidden = !cue;
    slider.value = String(previewView.slot);
    keyframes.setPlaying(frame.segment);
    loader.prefer(previewView.slot);
    draw();
  });
  preview.addEventListener('stop', () => {
    previewView = null;
    $('subtitle').hidden = true;
    $('preview-controls').hidden = true;
    $('time-controls').hidden = false;
    $('preview-path').textContent = '▶ Preview path';
    $('preview-path').setAttribute('aria-pressed', 'false');
    keyframes.setPlaying(-1);
    if (before) Object.assign(camera, before.camera);
    slider.value = String(camera.slot);
    before = null;
    draw();
  });
  $('preview-path').addEventListener('click', () => (preview.active ? stopPreview() : startPreview()));
  $('preview-play').addEventListener('click', () => (preview.playing ? preview.pause() : preview.play()));
  preview.addEventListener('state', () => ($('preview-play').textContent = preview.playing ? '⏸' : '▶'));
  $('preview-position').addEventListener('input', () => {
    preview.pause();
    preview.seek(Number($('preview-position').value));
  });

  // --- the farm -------------------------------------------------------------
  let farmKnown = null;  // the last answer of GET /api/farm
  async function checkFarm() {
    const s = farmKnown = await farm.farmStatus();
    const badge = $('farm-status');
    badge.dataset.state = s.reachable ? 'reachable' : s.configured === false ? 'unconfigured' : 'unreachable';
    badge.textContent = s.reachable ? `farm: ${s.server}` : 'farm: offline';
    badge.title = s.message || '';
    return s;
  }
  function offline(status, reason) {
    const note = offlineNotice(status, reason);
    $('farm-offline-text').textContent = note.text;
    $('farm-offline-commands').textContent = note.commands;
    $('farm-offline-after').textContent = note.after;
    $('farm-offline').hidden = false;
  }
  $('submit-job').addEventListener('click', async () => {
    $('farm-offline').hidden = true;
    $('export-note').hidden = true;
    if (!readyOrSay()) return;
    const status = await checkFarm();
    if (!status.reachable) return offline(status, status.message || 'no answer');
    const r = await farm.submitJob(currentJobXml(), fileName());
    if (r.error) {
      if (r.status === 0 || r.status === 502 || r.status === 504) return offline(status, r.error);
      return problems.set('job', `the farm refused the job: ${r.error}`);
    }
    $('job-progress').hidden = false;
    $('result').hidden = true;
    $('job-id').textContent = `job ${r.jobId}`;
    $('job-preview').hidden = true;
    $('job-preview').removeAttribute('src');
    let previewSeq = 0;
    try {
      const last = await farm.watchJob(r.jobId, (p) => {
        $('job-stage').textContent = `${p.state}${p.stage ? ' · ' + p.stage : ''}`;
        $('job-bar').value = p.total > 0 ? p.done / p.total : 0;
        $('job-progress-text').textContent = `${p.done}/${p.total} ${p.unit || ''}${p.eta > 0 ? ', ETA ' + Math.round(p.eta) + ' s' : ''}`;
        if (p.preview > previewSeq) {  // the latest finished frame, shown once it has loaded
          const seq = previewSeq = p.preview;
          const img = $('job-preview');
          img.onload = () => { img.hidden = false; img.dataset.seq = String(seq); };
          img.src = farm.previewUrl(r.jobId, p.preview);
        }
      });
      if (last.state !== 'done') return problems.set('job', `job ${r.jobId} ${last.state}${last.error ? ': ' + last.error : ''}`);
      $('job-stage').textContent = 'done · fetching the video';
      const f = await farm.fetchResult(r.jobId);
      if (f.error) return problems.set('job', `fetching job ${r.jobId}: ${f.error}`);
      $('job-stage').textContent = `done · fetched ${f.file} (${f.bytes} bytes)`;
      $('result').hidden = false;
      $('result-video').src = f.url;
      $('result-link').href = f.url;
      $('result-link').download = f.file;
    } catch (e) {
      offline(status, `watching job ${r.jobId} failed: ${e.message}`);
    }
  });

  window.explorer = { manifest, context, camera, keyframes, transfer, loader, renderer, problems, preview, store, frames: 0,
                      current: () => current, shownView, shownCamera, renderView, keyframeOfView, setSlot, setZoom, draw, jobXml: currentJobXml, showKeyframe, checkFarm };
  restoreWork();
  // The video's settings open where there is room for them; closed, their summary says them.
  $('video-settings').open = $('side').clientWidth >= 900 || $('side').clientHeight >= 640;
  setSlot(0);
  loader.start(0);
  videoChanged();
  checkFarm();
  fitStage();
  canvas.focus({ preventScroll: true });
}

start().catch((e) => showMessage(`the page failed to start: ${e.stack || e.message}`));
