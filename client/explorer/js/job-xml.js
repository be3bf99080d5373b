// The page's keyframes and video settings as a video job XML
// (docs/job-format.md; farm/job/job_parser.cpp is the authority, and the
// browser tests parse what this writes with it and render it), and back.

export const EASINGS = ['linear', 'smooth', 'spline'];

export function escapeXml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&apos;' })[c]);
}

// A number without float noise: at most `digits` decimals, no trailing zeros.
export function num(v, digits = 4) {
  const s = Number(v).toFixed(digits);
  return s.includes('.') ? s.replace(/\.?0+$/, '') : s;
}

// The dataset as the samples job named it, with what its values and steps
// mean when the set says (units, physical time: the video's time label uses them).
function datasetElement(dataset, raw) {
  const source = dataset?.source || 'gen:taylor-green';
  const attrs = [`source="${escapeXml(source)}"`];
  if (source === 'vdb') {
    attrs.push(`path="${escapeXml(dataset.path)}"`);
    if (dataset.grid) attrs.push(`grid="${escapeXml(dataset.grid)}"`);
  } else if (Array.isArray(dataset?.dims)) {
    attrs.push(`resolution="${dataset.dims[0]}"`);  // the generators make cubes
  }
  if (dataset?.timesteps) attrs.push(`timesteps="${dataset.timesteps}"`);
  if (raw?.variable?.units) attrs.push(`units="${escapeXml(raw.variable.units)}"`);
  if (raw?.time?.perStep > 0) {
    if (raw.time.start) attrs.push(`time-start="${num(raw.time.start, 9)}"`);
    attrs.push(`time-per-step="${num(raw.time.perStep, 9)}"`);
    if (raw.time.units) attrs.push(`time-units="${escapeXml(raw.time.units)}"`);
  }
  return `<dataset ${attrs.join(' ')}/>`;
}

// The job's first lines, through what it has besides its frames: the XML
// declaration, <job>, the set's dataset and curves, the effects and the
// imported elements kept verbatim (`state`: as jobXml's).
function jobHead(kind, state, manifest) {
  const lines = ['<?xml version="1.0" encoding="UTF-8"?>',
    `<!-- Made by the volfarm explorer from the sample set of job "${escapeXml(manifest.job).replace(/--/g, '- -')}". -->`,
    `<job kind="${kind}" name="${escapeXml(state.name)}">`,
    `  ${datasetElement(manifest.dataset, manifest.raw)}`,
    `  <transfer curves="${manifest.curves}" sigma="${num(manifest.sigma, 6)}"/>`];
  const effects = Object.entries(state.effects || {}).map(([k, v]) => `${k}="${escapeXml(v)}"`);
  if (state.timeBlend) effects.push('time-blend="true"');
  if (effects.length) lines.push(`  <effects ${effects.join(' ')}/>`);
  for (const e of state.extra || []) lines.push(`  ${e}`);
  return lines;
}

// One <keyframe> (see jobXml for `k`), as lines.
function keyframeLines(k) {
  const attrs = [`azimuth="${num(k.azimuth, 3)}"`, `zenith="${num(k.zenith, 3)}"`, `zoom="${num(k.zoom, 4)}"`,
                 `roll="${num(k.roll, 3)}"`, `time="${num(k.time, 4)}"`];
  if (k.hold !== undefined) attrs.push(`hold="${num(k.hold, 3)}"`);
  if (k.transition !== null && k.transition !== undefined && k.transition !== '') attrs.push(`transition="${num(k.transition, 3)}"`);
  if (k.interpolation) attrs.push(`interpolation="${k.interpolation}"`);
  const lines = [`  <keyframe ${attrs.join(' ')}>`];
  for (const r of k.ranges) lines.push(`    <range index="${r.index}" color="${r.color}" alpha="${num(r.alpha, 4)}"/>`);
  if (k.annotation && k.annotation.trim()) lines.push(`    <annotation>${escapeXml(k.annotation.trim())}</annotation>`);
  lines.push('  </keyframe>');
  return lines;
}

// state: {name, video: {width, height, fps, duration, bitrate}, timeBlend,
//         keyframes: [{azimuth, zenith, zoom, roll, time, hold, transition
//         (null: shared), interpolation, annotation, ranges: [{index, color, alpha}]}],
//         effects: {attribute: value} besides time-blend, extra: [verbatim XML
//         of imported elements the page does not edit]}
export function jobXml(state, manifest) {
  const v = state.video;
  const lines = jobHead('video', state, manifest);
  lines.push(`  <video width="${v.width}" height="${v.height}" fps="${num(v.fps, 3)}" duration="${num(v.duration, 3)}" bitrate="${escapeXml(v.bitrate)}"/>`);
  for (const k of state.keyframes) lines.push(...keyframeLines(k));
  lines.push('</job>', '');
  return lines.join('\n');
}

// One view as an image job (render this view, js/render-view.js): the frame
// a video shows at a keyframe of it ("the frame on a keyframe is the image job
// of that keyframe", docs/job-format.md). state: {name, width, height, view:
// {azimuth, zenith, zoom, roll, time, ranges}, effects, extra} (as jobXml's;
// the time is a whole step, so time blending has nothing to blend). Without
// a <quality> of the job's own, the accuracy estimate is off: its pilot costs
// an image about its render again (docs/explorer.md, "Render this view"),
// and without a target it does not change a pixel.
export function imageJobXml(state, manifest) {
  const lines = jobHead('image', { ...state, timeBlend: false }, manifest);
  if (!(state.extra || []).some((e) => /^<quality[\s/>]/.test(e))) lines.push('  <quality estimate="false"/>');
  lines.push(`  <image width="${state.width}" height="${state.height}" format="png"/>`);
  const { azimuth, zenith, zoom, roll, time, ranges } = state.view;
  lines.push(...keyframeLines({ azimuth, zenith, zoom, roll, time, ranges }));
  lines.push('</job>', '');
  return lines.join('\n');
}

// The checks the farm's parser makes of what this page lets one type (the
// parser makes them all again; this says what is wrong before sending), as
// {field: 'size' | 'fps' | 'duration' | 'bitrate', text}.
export function checkVideo(v) {
  const problems = [];
  const even = (x) => Number.isInteger(x) && x % 2 === 0;
  if (!even(v.width) || v.width < 16 || v.width > 7680) problems.push({ field: 'size', text: 'the width must be even, 16 to 7680' });
  if (!even(v.height) || v.height < 16 || v.height > 4320) problems.push({ field: 'size', text: 'the height must be even, 16 to 4320' });
  if (!(v.fps > 0 && v.fps <= 240)) problems.push({ field: 'fps', text: 'fps must be more than 0 and at most 240' });
  if (!(v.duration > 0 && v.duration <= 36000)) problems.push({ field: 'duration', text: 'the duration must be more than 0 and at most 36000 seconds' });
  const m = /^([0-9]+(\.[0-9]+)?)([kKmM]?)$/.exec(String(v.bitrate).trim());
  const bps = m ? Number(m[1]) * ({ '': 1, k: 1e3, K: 1e3, m: 1e6, M: 1e6 })[m[3]] : NaN;
  if (!(bps >= 1e4 && bps <= 1e9)) problems.push({ field: 'bitrate', text: 'the bit rate must be like 4M or 800k, from 10k to 1000M' });
  return problems;
}

// The seconds the keyframes' own timing asks for: every hold plus every
// transition but the last keyframe's (which the farm ignores), or null when
// some segment has no transition (then the duration shares what is left).
export function timingSeconds(keyframes) {
  let total = 0;
  for (let i = 0; i < keyframes.length; ++i) {
    const k = keyframes[i];
    total += Number(k.hold) || 0;
    if (i + 1 < keyframes.length) {
      if (k.transition === null || k.transition === undefined || k.transition === '') return null;
      total += Number(k.transition);
    }
  }
  return total;
}

export class JobImportError extends Error {}

function attr(el, name, fallback) {
  return el.hasAttribute(name) ? el.getAttribute(name) : fallback;
}

function number(el, name, fallback) {
  if (!el.hasAttribute(name)) return fallback;
  const v = Number(el.getAttribute(name));
  if (!Number.isFinite(v)) throw new JobImportError(`<${el.tagName}> ${name}="${el.getAttribute(name)}" is not a number`);
  return v;
}

// Keyframes in document order, <repeat count="n"> expanded as the farm does.
function keyframeElements(parent) {
  const out = [];
  for (const el of parent.children) {
    if (el.tagName === 'keyframe') out.push(el);
    else if (el.tagName === 'repeat') {
      const n = number(el, 'count', 1);
      const inner = keyframeElements(el);
      for (let i = 0; i < n; ++i) out.push(...inner);
    }
  }
  return out;
}

const EDITED = new Set(['dataset', 'transfer', 'video', 'keyframe', 'repeat', 'effects', 'image', 'samples']);

// A job XML (as text) into the page's state; `manifest` gives the curves'
// count and palette. Throws JobImportError saying what is wrong.
export function parseJobXml(text, manifest) {
  const doc = new DOMParser().parseFromString(text, 'application/xml');
  const error = doc.querySelector('parsererror');
  if (error) throw new JobImportError(`not well-formed XML: ${error.textContent.trim().split('\n')[0]}`);
  const job = doc.documentElement;
  if (job.tagName !== 'job') throw new JobImportError(`the root element is <${job.tagName}>, not <job>`);
  const warnings = [];
  const transfer = job.querySelector(':scope > transfer');
  const curves = transfer ? number(transfer, 'curves', 6) : 6;
  if (curves !== manifest.curves)
    throw new JobImportError(`the job has ${curves} curves, this sample set ${manifest.curves}: its colours and opacities do not fit`);
  const dataset = job.querySelector(':scope > dataset');
  if (dataset && manifest.dataset && attr(dataset, 'source', '') !== manifest.dataset.source)
    warnings.push(`the job renders ${attr(dataset, 'source', '?')}, this sample set shows ${manifest.dataset.source}; exporting writes this set's dataset`);
  const videoEl = job.querySelector(':scope > video');
  const video = {
    width: videoEl ? number(videoEl, 'width', 640) : 640,
    height: videoEl ? number(videoEl, 'height', 360) : 360,
    fps: videoEl ? number(videoEl, 'fps', 25) : 25,
    duration: videoEl ? number(videoEl, 'duration', 4) : 4,
    bitrate: videoEl ? attr(videoEl, 'bitrate', '4M') : '4M',
  };
  const effects = job.querySelector(':scope > effects');
  const timeBlend = effects ? ['true', '1'].includes(attr(effects, 'time-blend', 'false')) : false;
  const extra = [];
  const serializer = new XMLSerializer();
  for (const el of job.children) if (!EDITED.has(el.tagName)) extra.push(serializer.serializeToString(el));
  const effectAttrs = {};  // shading and the like, kept as they were
  if (effects) for (const a of effects.attributes) if (a.name !== 'time-blend') effectAttrs[a.name] = a.value;
  const keyframes = keyframeElements(job).map((el, i) => {
    const rangeEls = [...el.children].filter((c) => c.tagName === 'range');
    // Without ranges every curve shows at 0.5; with ranges only those (docs/job-format.md).
    const ranges = manifest.palette.map((color, index) => ({ index, color, alpha: rangeEls.length ? 0 : 0.5 }));
    for (const r of rangeEls) {
      const index = number(r, 'index', -1);
      if (!(index >= 0 && index < curves)) throw new JobImportError(`keyframe ${i + 1}: range index="${attr(r, 'index', '')}" is not a curve of this set`);
      ranges[index] = { index, color: attr(r, 'color', manifest.palette[index]), alpha: number(r, 'alpha', 1) };
    }
    const annotation = [...el.children].find((c) => c.tagName === 'annotation');
    const interpolation = attr(el, 'interpolation', 'linear');
    if (!EASINGS.includes(interpolation)) throw new JobImportError(`keyframe ${i + 1}: interpolation="${interpolation}" is not one of ${EASINGS.join(', ')}`);
    return {
      azimuth: number(el, 'azimuth', 0),
      zenith: number(el, 'zenith', 90),
      zoom: number(el, 'zoom', 1),
      roll: number(el, 'roll', 0),
      time: number(el, 'time', 0),
      hold: number(el, 'hold', 0),
      transition: el.hasAttribute('transition') ? number(el, 'transition', 0) : null,
      interpolation,
      annotation: annotation ? annotation.textContent.trim() : '',
      ranges,
    };
  });
  return { name: attr(job, 'name', 'explorer-video'), video, timeBlend, effects: effectAttrs, keyframes, extra, warnings };
}
