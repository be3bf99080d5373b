// The video job's keyframes as the farm animates them, for the page's path
// preview and its timing warnings: a port of farm/animation (keyframe_timeline,
// keyframe_path, spline_camera_path, orbit_angles, subtitle_cues) and of
// orbitFrame in farm/render/camera.cpp. docs/job-format.md "Keyframe timing"
// says what it does; the browser tests compare every frame with the farm's own
// interpolation (tests/explorer/frame_path.cpp).
//
// A keyframe here is the page's: {azimuth, zenith, zoom, roll, time, hold,
// transition (null: shares the rest), interpolation ('linear' | 'smooth' |
// 'spline'), annotation, ranges: [{index, color: '#rrggbb', alpha}]}.

import { wrap360 } from './sphere.js';

const DEG = Math.PI / 180;
const TIME_EPSILON = 1e-9;  // frame times and summed durations differ by rounding only

// --- small vectors ----------------------------------------------------------
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const length = (a) => Math.sqrt(dot(a, a));
const normalize = (a) => {
  const l = length(a);
  return l > 0 ? scale(a, 1 / l) : [0, 0, 0];
};
const lerp = (a, b, t) => a + (b - a) * t;
const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));
const smoothstep = (t) => t * t * (3 - 2 * t);

// --- orbit angles (farm/animation/orbit_angles, farm/render/camera) -------------
const wrapAzimuth = wrap360;

// b - a along the shorter arc, in (-180, 180].
export function shortestAzimuthDelta(a, b) {
  let d = (b - a) % 360;
  if (d > 180) d -= 360;
  if (d <= -180) d += 360;
  return d;
}

const lerpAzimuth = (a, b, t) => wrapAzimuth(a + shortestAzimuthDelta(a, b) * t);
const lerpRoll = (a, b, t) => shortestAzimuthDelta(0, a + shortestAzimuthDelta(a, b) * t);

// The axes of a view: roll 0 is the spherical basis (right = e_phi, up = -e_theta).
export function orbitFrame(view) {
  const th = view.zenith * DEG, ph = wrapAzimuth(view.azimuth) * DEG;
  const st = Math.sin(th), ct = Math.cos(th), sp = Math.sin(ph), cp = Math.cos(ph);
  const er = [st * cp, st * sp, ct], etheta = [ct * cp, ct * sp, -st], ephi = [-sp, cp, 0];
  const r = (view.roll || 0) * DEG, cr = Math.cos(r), sr = Math.sin(r);
  return { position: er, right: add(scale(ephi, cr), scale(etheta, sr)), up: add(scale(etheta, -cr), scale(ephi, sr)) };
}

const orbitDirection = (azimuth, zenith) => orbitFrame({ azimuth, zenith, roll: 0 }).position;

// Angles of a position; on the Z axis the azimuth is kept from `previous`.
function anglesOf(p, previous) {
  const v = { ...previous };
  const r = length(p);
  if (!(r > 1e-6)) return v;
  const axial = Math.sqrt(p[0] * p[0] + p[1] * p[1]);
  v.zenith = Math.atan2(axial, p[2]) / DEG;
  if (axial > 1e-6 * r) v.azimuth = wrapAzimuth(Math.atan2(p[1], p[0]) / DEG);
  return v;
}

function viewWithUp(position, up, previous) {
  const v = anglesOf(position, previous);
  const upright = orbitFrame({ azimuth: v.azimuth, zenith: v.zenith, roll: 0 });
  v.roll = shortestAzimuthDelta(0, Math.atan2(dot(up, upright.right), dot(up, upright.up)) / DEG);
  return v;
}

// --- timing (farm/animation/keyframe_timeline) --------------------------------
const hasTransition = (k) => k.transition !== null && k.transition !== undefined && k.transition !== '';

// round(duration * fps), half up, at least 1.
export function videoFrameCount(video) {
  const frames = Math.floor(video.duration * video.fps + 0.5);
  return frames >= 1 ? frames : 1;
}

export class KeyframeTimeline {
  constructor(keyframes, video) {
    if (!keyframes.length) throw new Error('a video needs at least one keyframe');
    if (!(video.fps > 0)) throw new Error('video fps must be positive');
    this.fps = video.fps;
    this.frameCount = videoFrameCount(video);
    const n = keyframes.length, span = this.animationEnd();
    const hold = keyframes.map((k) => Math.max(0, Number(k.hold) || 0));
    const transition = new Array(Math.max(0, n - 1)).fill(0);
    let explicitSum = hold.reduce((a, b) => a + b, 0), implicitCount = 0;
    for (let k = 0; k + 1 < n; ++k) {
      if (hasTransition(keyframes[k])) {
        transition[k] = Math.max(0, Number(keyframes[k].transition));
        explicitSum += transition[k];
      } else {
        ++implicitCount;
      }
    }
    let implicitTransition = 0;
    if (explicitSum > span) {
      const s = explicitSum > 0 ? span / explicitSum : 0;
      for (let k = 0; k < n; ++k) hold[k] *= s;
      for (let k = 0; k + 1 < n; ++k) if (hasTransition(keyframes[k])) transition[k] *= s;
    } else if (implicitCount > 0) {
      implicitTransition = (span - explicitSum) / implicitCount;
    } else {
      hold[n - 1] += span - explicitSum;  // every segment explicit: hold the last keyframe
    }
    this.arrive = [];
    this.leave = [];
    let t = 0;
    for (let k = 0; k < n; ++k) {
      this.arrive.push(t);
      t += hold[k];
      this.leave.push(t);
      if (k + 1 < n) t += hasTransition(keyframes[k]) ? transition[k] : implicitTransition;
    }
  }

  frameTime(frame) { return frame / this.fps; }
  animationEnd() { return (this.frameCount - 1) / this.fps; }
  videoEnd() { return this.frameCount / this.fps; }
  transitionTime(k) { return this.arrive[k + 1] - this.leave[k]; }

  // {segment, fraction} at time t; a zero-length segment goes to the later keyframe.
  locate(t) {
    t = clamp(t, 0, this.animationEnd());
    let k = 0;
    while (k + 1 < this.arrive.length && this.arrive[k + 1] <= t + TIME_EPSILON) ++k;
    if (k + 1 === this.arrive.length || t <= this.leave[k] + TIME_EPSILON) return { segment: k, fraction: 0 };
    const len = this.transitionTime(k);
    return { segment: k, fraction: len > 0 ? clamp((t - this.leave[k]) / len, 0, 1) : 1 };
  }
}

// --- the spline path (farm/animation/spline_camera_path) ------------------------
const SAMPLES = 256;
const OPPOSITE_COSINE = -0.98;
const MIN_ZOOM = 1e-3;
const MIN_ARC = 1e-9;
const POLE_NEAR = 5, POLE_FAR = 20;

function nearPole(p) {
  const fromPole = Math.acos(clamp(Math.abs(p[2]), 0, 1)) / DEG;
  const u = clamp((POLE_FAR - fromPole) / (POLE_FAR - POLE_NEAR), 0, 1);
  return u * u * (3 - 2 * u);
}

function catmullRom(p0, p1, p2, p3, s) {
  const s2 = s * s, s3 = s2 * s;
  if (typeof p0 === 'number')
    return (p1 * 2 + (p2 - p0) * s + (p0 * 2 - p1 * 5 + p2 * 4 - p3) * s2 + (p1 * 3 - p0 - p2 * 3 + p3) * s3) * 0.5;
  return [0, 1, 2].map((i) => catmullRom(p0[i], p1[i], p2[i], p3[i], s));
}

function turnAlong(v, from, to) {
  const axis = cross(from, to);
  const c = dot(from, to);
  if (c > -0.999) v = add(add(scale(v, c), cross(axis, v)), scale(axis, dot(axis, v) / (1 + c)));
  return normalize(sub(v, scale(to, dot(v, to))));
}

function rollUp(up, position, angle) {
  const right = cross(scale(position, -1), up);
  return add(scale(up, Math.cos(angle)), scale(right, Math.sin(angle)));
}

const rollBetween = (from, to, position) => Math.atan2(dot(to, cross(scale(position, -1), from)), dot(to, from));

function wrapRadians(a) {
  a -= 2 * Math.PI * Math.round(a / (2 * Math.PI));  // std::remainder
  return a <= -Math.PI ? a + 2 * Math.PI : a;
}

function sharedRate(a0, l0, a1, l1) {
  const r0 = a0 / l0, r1 = a1 / l1;
  if (!(r0 * r1 > 0)) return 0;
  const mean = (a0 + a1) / (l0 + l1);
  const limit = 3 * Math.min(Math.abs(r0), Math.abs(r1));
  return clamp(mean, -limit, limit);
}

const viewOf = (k) => ({ azimuth: Number(k.azimuth), zenith: Number(k.zenith), zoom: Number(k.zoom), roll: Number(k.roll) || 0 });

export class SplineCameraPath {
  constructor(keyframes) {
    this.directions = keyframes.map((k) => orbitDirection(Number(k.azimuth), Number(k.zenith)));
    this.zooms = keyframes.map((k) => Number(k.zoom));
    this.views = keyframes.map(viewOf);
    const segments = Math.max(0, keyframes.length - 1);
    this.cumulative = [];
    this.uprightTurn = [];
    this.spread = new Array(segments).fill(0);
    this.spline = [];
    for (let s = 0; s < segments; ++s) {
      const table = new Array(SAMPLES + 1).fill(0), turn = new Array(SAMPLES + 1).fill(0);
      this.cumulative.push(table);
      this.uprightTurn.push(turn);
      let prev = this.directions[s];
      let upright = { ...this.views[s], roll: 0 };
      let uprightUp = orbitFrame(upright).up;
      for (let j = 1; j <= SAMPLES; ++j) {
        let p = this.curvePoint(s, j);
        if (length(p) === 0) p = prev;
        const chord = length(sub(p, prev));
        table[j] = table[j - 1] + 2 * Math.asin(Math.min(1, chord * 0.5));
        upright = anglesOf(p, upright);
        const nextUp = orbitFrame(upright).up;
        const step = rollBetween(turnAlong(uprightUp, prev, p), nextUp, p);
        turn[j] = turn[j - 1] + (1 - nearPole(normalize(add(prev, p)))) * step;
        uprightUp = nextUp;
        prev = p;
      }
      this.spline.push(keyframes[s].interpolation === 'spline' && !this.followsAngles(s) && this.segmentLength(s) > MIN_ARC);
      if (this.followsAngles(s)) continue;
      const end = this.carry(s, 1);
      const arrival = rollBetween(end.up, orbitFrame(this.views[s + 1]).up, end.direction);
      this.spread[s] = wrapRadians(arrival - turn[SAMPLES]);
    }
    this.startSlope = [...this.spread];
    this.endSlope = [...this.spread];
    for (let s = 0; s + 1 < segments; ++s) {
      if (!this.spline[s] || !this.spline[s + 1]) continue;
      const rate = sharedRate(this.spread[s], this.segmentLength(s), this.spread[s + 1], this.segmentLength(s + 1));
      this.endSlope[s] = rate * this.segmentLength(s);
      this.startSlope[s + 1] = rate * this.segmentLength(s + 1);
    }
  }

  segmentLength(s) { return this.cumulative[s][SAMPLES]; }
  followsAngles(s) { return dot(this.directions[s], this.directions[s + 1]) < OPPOSITE_COSINE; }

  controls(s) {
    const last = this.directions.length - 1;
    const i = [Math.max(0, s - 1), s, s + 1, Math.min(last, s + 2)];
    return { p: i.map((k) => this.directions[k]), z: i.map((k) => this.zooms[k]) };
  }

  curvePoint(s, j) {
    if (j === 0) return this.directions[s];
    const { p } = this.controls(s);
    return normalize(catmullRom(p[0], p[1], p[2], p[3], j / SAMPLES));
  }

  carry(s, parameter) {
    const t = clamp(parameter, 0, 1) * SAMPLES;
    const whole = Math.min(Math.floor(t), SAMPLES);
    const c = { direction: this.directions[s], up: orbitFrame(this.views[s]).up };
    const step = (p) => {
      if (length(p) === 0) p = c.direction;
      c.up = turnAlong(c.up, c.direction, p);
      c.direction = p;
    };
    for (let j = 1; j <= whole; ++j) step(this.curvePoint(s, j));
    if (t > whole) {
      const { p } = this.controls(s);
      step(normalize(catmullRom(p[0], p[1], p[2], p[3], parameter)));
    }
    return c;
  }

  curveParameter(s, fraction) {
    const table = this.cumulative[s], total = table[SAMPLES];
    if (!(total > MIN_ARC)) return fraction;
    const target = clamp(fraction, 0, 1) * total;
    let j = 0;
    while (j + 1 <= SAMPLES && table[j + 1] <= target) ++j;
    j = clamp(j, 0, SAMPLES - 1);
    const piece = table[j + 1] - table[j];
    return (j + (piece > 0 ? (target - table[j]) / piece : 0)) / SAMPLES;
  }

  rollAt(s, parameter, fraction) {
    const turn = this.uprightTurn[s];
    const t = clamp(parameter, 0, 1) * SAMPLES;
    const j = Math.min(Math.floor(t), SAMPLES - 1);
    const followed = turn[j] + (turn[j + 1] - turn[j]) * (t - j);
    const u = clamp(fraction, 0, 1), u2 = u * u, u3 = u2 * u;
    return followed + (u3 - 2 * u2 + u) * this.startSlope[s] + (3 * u2 - 2 * u3) * this.spread[s] + (u3 - u2) * this.endSlope[s];
  }

  at(s, fraction, previous) {
    const { z } = this.controls(s);
    if (this.followsAngles(s)) {
      const u = clamp(fraction, 0, 1), a = this.views[s], b = this.views[s + 1];
      return { azimuth: lerpAzimuth(a.azimuth, b.azimuth, u), zenith: lerp(a.zenith, b.zenith, u),
               zoom: Math.max(MIN_ZOOM, catmullRom(z[0], z[1], z[2], z[3], u)), roll: lerpRoll(a.roll, b.roll, u) };
    }
    const param = this.curveParameter(s, fraction);
    const carried = this.carry(s, param);
    const up = rollUp(carried.up, carried.direction, this.rollAt(s, param, fraction));
    const v = viewWithUp(carried.direction, up, previous);
    v.zoom = Math.max(MIN_ZOOM, catmullRom(z[0], z[1], z[2], z[3], param));
    return v;
  }
}

// --- frames and cues (farm/animation/keyframe_path, subtitle_cues) --------------
function hexToRgb(hex) {
  const v = parseInt(String(hex).slice(1), 16);
  return [(v >> 16) & 255, (v >> 8) & 255, v & 255].map((c) => c / 255);
}

function rgbToHex(rgb) {
  return '#' + rgb.map((c) => Math.round(clamp(c, 0, 1) * 255).toString(16).padStart(2, '0')).join('');
}

// Subranges blended by index; one only a side has is taken as it is.
export function lerpRanges(a, b, t) {
  const byIndex = new Map();
  for (const r of b) byIndex.set(r.index, { ...r });
  for (const r of a) {
    const other = byIndex.get(r.index);
    if (!other) byIndex.set(r.index, { ...r });
    else {
      const ca = hexToRgb(r.color), cb = hexToRgb(other.color);
      byIndex.set(r.index, { index: r.index, color: rgbToHex(ca.map((c, i) => c * (1 - t) + cb[i] * t)),
                             alpha: lerp(Number(r.alpha), Number(other.alpha), t) });
    }
  }
  return [...byIndex.values()].sort((x, y) => x.index - y.index);
}

// One {azimuth, zenith, zoom, roll, time, ranges, segment} per video frame.
export function interpolateFrames(keyframes, video) {
  const timeline = new KeyframeTimeline(keyframes, video);
  const spline = new SplineCameraPath(keyframes);
  const frames = [];
  for (let i = 0; i < timeline.frameCount; ++i) {
    const pos = timeline.locate(timeline.frameTime(i));
    const a = keyframes[pos.segment];
    if (pos.fraction <= 0) {
      const v = viewOf(a);
      frames.push({ ...v, azimuth: wrapAzimuth(v.azimuth), time: Number(a.time), ranges: lerpRanges(a.ranges, a.ranges, 0), segment: pos.segment });
      continue;
    }
    const b = keyframes[pos.segment + 1];
    const u = pos.fraction;
    const e = a.interpolation === 'smooth' ? smoothstep(u) : u;
    let view;
    if (a.interpolation === 'spline') {
      const previous = frames.length ? frames[frames.length - 1] : viewOf(a);
      view = spline.at(pos.segment, pos.fraction, { azimuth: previous.azimuth, zenith: previous.zenith, zoom: previous.zoom, roll: previous.roll });
    } else {
      const va = viewOf(a), vb = viewOf(b);
      view = { azimuth: lerpAzimuth(va.azimuth, vb.azimuth, e), zenith: lerp(va.zenith, vb.zenith, e),
               zoom: lerp(va.zoom, vb.zoom, e), roll: lerpRoll(va.roll, vb.roll, e) };
    }
    frames.push({ azimuth: view.azimuth, zenith: view.zenith, zoom: view.zoom, roll: view.roll,
                  time: lerp(Number(a.time), Number(b.time), e), ranges: lerpRanges(a.ranges, b.ranges, e), segment: pos.segment });
  }
  return frames;
}

// When each annotation shows: [{keyframe, start, end, text}], from the time
// its keyframe is reached to the time the next one is (the last until the
// video's end), for every annotated keyframe (end == start: it never shows).
export function annotationTimes(keyframes, video) {
  const timeline = new KeyframeTimeline(keyframes, video);
  const out = [];
  const n = keyframes.length;
  keyframes.forEach((k, i) => {
    const text = String(k.annotation || '').trim();
    if (!text) return;
    out.push({ keyframe: i, start: timeline.arrive[i], end: i + 1 < n ? timeline.arrive[i + 1] : timeline.videoEnd(), text });
  });
  return out;
}

// The video's subtitle cues: the annotations that show at all.
export function subtitleCues(keyframes, video) {
  return annotationTimes(keyframes, video).filter((c) => c.end > c.start);
}

// The step a fractional time shows without time blending: the nearest, half up (farm/animation/time_sample).
export function nearestStep(time, timesteps) {
  const last = Math.max(1, timesteps) - 1;
  const t = clamp(Number.isFinite(time) ? time : 0, 0, last);
  return clamp(Math.floor(t + 0.5), 0, last);
}
