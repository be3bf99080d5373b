// What the pictures show, in the data's own terms: the variable and its
// units, the data values along the transfer function's axis, each subrange's
// interval of values, and the physical time of a step. From the manifest's
// optional "variable" and "time" (farm/samples/manifest_json.cpp); a set
// written before them has its value range and step numbers only.

import { num } from './job-xml.js';

// Where a Gaussian of width sigma is above half its peak: centre +- this.
const HALF_WIDTH = Math.sqrt(2 * Math.log(2));

export class DataContext {
  constructor(manifest) {
    const raw = manifest.raw || {};
    const range = raw.dataset?.valueRange || [0, 1];
    this.variable = raw.variable?.name || '';
    this.units = raw.variable?.units || '';
    const axis = raw.variable?.transferAxis;
    this.axis = Array.isArray(axis) && axis[1] > axis[0] ? axis : [range[0], range[1] > range[0] ? range[1] : range[0] + 1];
    this.valueRange = range;
    this.time = raw.time && raw.time.perStep > 0 ? { start: Number(raw.time.start) || 0, perStep: raw.time.perStep, units: raw.time.units || '' } : null;
    this.sigma = manifest.sigma;
    this.centres = manifest.centres;
    const span = this.axis[1] - this.axis[0];
    this.decimals = Math.min(6, Math.max(0, 2 - Math.floor(Math.log10(span))));
  }

  // The data value at the transfer function's x in [0, 1].
  valueAt(x) {
    return this.axis[0] + x * (this.axis[1] - this.axis[0]);
  }

  format(v, decimals = this.decimals) {
    if (v !== 0 && (Math.abs(v) >= 1e5 || Math.abs(v) < 1e-4)) return Number(v).toPrecision(3).replace(/\.?0+e/, 'e');
    return num(v, decimals);
  }

  // "vorticity magnitude [1/s]", or "value" for a set that does not say.
  variableLabel() {
    const name = this.variable || 'value';
    return this.units ? `${name} [${this.units}]` : name;
  }

  // Subrange i's values above half its peak, [lo, hi].
  interval(i) {
    const w = HALF_WIDTH * this.sigma;
    return [this.valueAt(Math.max(0, this.centres[i] - w)), this.valueAt(Math.min(1, this.centres[i] + w))];
  }

  intervalText(i) {
    const [lo, hi] = this.interval(i);
    return `${this.format(lo)}–${this.format(hi)}`;
  }

  // Axis ticks: round data values inside the axis, with their x in [0, 1].
  ticks(count = 5) {
    const [lo, hi] = this.axis;
    const raw = (hi - lo) / count;
    const p = 10 ** Math.floor(Math.log10(raw));
    const step = [1, 2, 2.5, 5, 10].map((m) => m * p).find((s) => s >= raw) || 10 * p;
    const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9) + (step / p === 2.5 ? 1 : 0));
    const out = [];
    for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step)
      out.push({ x: (v - lo) / (hi - lo), text: this.format(Math.abs(v) < step * 1e-9 ? 0 : v, digits) });
    return out;
  }

  // The physical time of a (fractional) step as text, or '' when the job gave none.
  timeText(step) {
    if (!this.time) return '';
    const t = this.time.start + this.time.perStep * step;
    return `t = ${num(t, 6)}${this.time.units ? ' ' + this.time.units : ''}`;
  }

  // "step 3 · t = 0.3 s", or "step 3".
  stepText(step) {
    const t = this.timeText(step);
    return `step ${num(step, 2)}${t ? ' · ' + t : ''}`;
  }

  // The header's summary: variable, values, time per step.
  summary() {
    const parts = [`<b>${escapeHtml(this.variableLabel())}</b>`,
                   `values ${escapeHtml(this.format(this.valueRange[0]))} to ${escapeHtml(this.format(this.valueRange[1]))}`];
    if (this.time) parts.push(`${escapeHtml(num(this.time.perStep, 6))}${this.time.units ? ' ' + escapeHtml(this.time.units) : ''} per step`);
    return parts.join(' · ');
  }
}

function escapeHtml(text) {
  return String(text).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
}
