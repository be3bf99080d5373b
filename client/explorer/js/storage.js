// The page's work on a set, kept in the browser's local storage so that a
// reload (or farm-client view started again: it serves a set on the same port
// each time, so the page's origin is the same) finds it again: the keyframes
// with their thumbnails, the video settings and what an imported job had that
// the page does not edit. One entry per set, named by what identifies it.

const PREFIX = 'volfarm-explorer/v1/';

// The set's identity: its job and dataset, curves, time steps and views.
export function setKey(manifest) {
  const d = manifest.dataset || {};
  return PREFIX + JSON.stringify([manifest.job, d.source, d.path, d.grid, d.dims, manifest.curves, manifest.sigma,
                                  manifest.timesteps, manifest.views.length]);
}

export class WorkStore {
  // `onSaved(error)` hears of every save: '' or why the work could not be kept.
  constructor(manifest, onSaved = () => {}, storage = window.localStorage) {
    this.key = setKey(manifest);
    this.storage = storage;
    this.onSaved = onSaved;
    this.pending = null;
    this.error = '';
  }

  load() {
    try {
      const text = this.storage.getItem(this.key);
      return text ? JSON.parse(text) : null;
    } catch {
      return null;  // a damaged entry: start afresh
    }
  }

  // Saves `work()` soon (once for a burst of changes).
  saveSoon(work) {
    clearTimeout(this.pending);
    this.pending = setTimeout(() => this.save(work()), 150);
  }

  // Saves now what saveSoon would have saved (the page is going away).
  flush(work) {
    if (this.pending !== null) this.save(work());
  }

  save(work) {
    clearTimeout(this.pending);
    this.pending = null;
    try {
      this.storage.setItem(this.key, JSON.stringify(work));
      this.error = '';
    } catch (e) {
      this.error = `the keyframes could not be kept in the browser (${e.name}): export the job XML to keep them`;
    }
    this.onSaved(this.error);
    return this.error;
  }

  clear() {
    this.storage.removeItem(this.key);
  }
}
