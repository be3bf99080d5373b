// Downloads the strips of a sample set time step by time step, the shown
// step first (thesis 6.2.2: "time steps that have been downloaded are
// available for viewing immediately"). The files are kept as they came
// (compressed); decode() turns a step's files into pixels when the renderer
// needs them, so a long series costs its download size in memory, not its
// decoded size.

import { filesOfSlot } from './manifest.js';
import { decodePngGray16 } from './png16.js';

export class StripLoader extends EventTarget {
  constructor(manifest, baseUrl, { concurrency = 6 } = {}) {
    super();
    this.manifest = manifest;
    this.baseUrl = baseUrl;
    this.concurrency = concurrency;
    const n = manifest.timesteps.length;
    this.states = new Array(n).fill('waiting');
    this.errors = new Array(n).fill('');
    this.files = new Array(n).fill(null);
    this.queue = [];
    this.running = 0;
    this.started = false;
  }

  // Loads every step, `first` first, then the ones after it, then the ones before.
  start(first = 0) {
    if (this.started) return;
    this.started = true;
    const n = this.states.length;
    for (let i = 0; i < n; ++i) this.queue.push((first + i) % n);
    for (let i = 0; i < Math.min(2, n); ++i) this.next();
  }

  // Moves a step to the front of the queue (the user asked for it).
  prefer(slot) {
    const at = this.queue.indexOf(slot);
    if (at > 0) {
      this.queue.splice(at, 1);
      this.queue.unshift(slot);
    }
  }

  // Loads a step that failed once more (the user chose it again); else nothing.
  retry(slot) {
    if (this.states[slot] !== 'failed') return;
    this.errors[slot] = '';
    this.queue.unshift(slot);
    this.next();
  }

  ready(slot) {
    return this.states[slot] === 'ready';
  }

  readyCount() {
    return this.states.filter((s) => s === 'ready').length;
  }

  async next() {
    if (!this.queue.length) return;
    const slot = this.queue.shift();
    this.setState(slot, 'loading');
    try {
      this.files[slot] = await this.fetchSlot(slot);
      this.setState(slot, 'ready');
    } catch (e) {
      this.errors[slot] = e.message;
      this.setState(slot, 'failed');
    }
    this.next();
  }

  setState(slot, state) {
    this.states[slot] = state;
    this.dispatchEvent(new CustomEvent('slot', { detail: { slot, state, error: this.errors[slot] } }));
  }

  async fetchSlot(slot) {
    const rings = filesOfSlot(this.manifest, slot);
    const names = [];
    for (const r of rings) names.push(...r.groups, ...r.depth, ...r.layers.flat());
    const got = new Map();
    let cursor = 0;
    const worker = async () => {
      while (cursor < names.length) {
        const name = names[cursor++];
        let response;
        try {
          response = await fetch(this.baseUrl + encodeURIComponent(name));
        } catch (e) {
          throw new Error(`${name}: ${e.message}`);
        }
        if (!response.ok) throw new Error(`${name}: HTTP ${response.status} ${response.statusText}`);
        got.set(name, await response.blob());
      }
    };
    await Promise.all(Array.from({ length: Math.min(this.concurrency, names.length) }, worker));
    const file = (n) => ({ name: n, blob: got.get(n) });
    return rings.map((r) => ({ ring: r.ring, groups: r.groups.map(file), depth: r.depth.map(file),
                               layers: r.layers.map((kind) => kind.map(file)) }));
  }

  // The pixels of a loaded step: per ring, an ImageBitmap per curve group
  // (no colour conversion: the channels are codes, not colours), version 2's
  // layer strips the same way (per kind, per group), and version 1's 16-bit
  // image per curve's depth.
  async decode(slot) {
    if (!this.ready(slot)) throw new Error(`time step ${this.manifest.timesteps[slot]} is not loaded`);
    const options = { colorSpaceConversion: 'none', premultiplyAlpha: 'none', imageOrientation: 'none' };
    const bitmap = async (f) => {
      try {
        return await createImageBitmap(f.blob, options);
      } catch (e) {
        throw new Error(`${f.name}: cannot be decoded as an image (${e.message})`);
      }
    };
    return Promise.all(this.files[slot].map(async (r) => ({
      ring: r.ring,
      groups: await Promise.all(r.groups.map(bitmap)),
      layers: await Promise.all(r.layers.map((kind) => Promise.all(kind.map(bitmap)))),
      depth: await Promise.all(r.depth.map(async (f) => decodePngGray16(await f.blob.arrayBuffer(), f.name))),
    })));
  }
}
