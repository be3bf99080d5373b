// Render this view at full quality (issue 25, docs/explorer.md "Render this
// view"): the view on screen, as a keyframe stores it (the shown camera,
// zoom, roll, time step, colours and opacities), sent to the farm as an image
// job of the canvas's own size; the farm's PNG is laid over the sample image
// on a canvas of its own, pixel for pixel where the canvas is (so it can be
// toggled against the preview), and can be kept as a keyframe's thumbnail.
// A render belongs to one view: when the view on screen changes it is hidden,
// and it shows again when that view comes back.

import { imageJobXml } from './job-xml.js';
import { sameView } from './keyframes.js';
import { offlineNotice } from './notices.js';
import * as farm from './farm.js';

const THUMBNAIL_WIDTH = 96;

const $ = (id) => document.getElementById(id);

export class RenderView extends EventTarget {
  // page: {manifest, problems, view() -> the view on screen as a keyframe
  // stores it, size() -> [width, height] of the canvas in pixels, job() ->
  // {effects, extra} the video job has, farmStatus() -> the last GET
  // /api/farm answer (or null), beforeRender() (stops the path preview)}.
  constructor(page) {
    super();
    this.page = page;
    this.overlay = $('full-render');
    this.button = $('render-view');
    this.compare = $('render-compare');
    this.keep = $('render-keep');
    this.status = $('render-status');
    this.rendered = null;  // {view, width, height, jobId, times}: the render on the overlay
    this.running = null;   // the view being rendered
    this.last = null;      // what the last click did (the browser tests read it)
    this.button.addEventListener('click', () => this.render());
    this.compare.addEventListener('change', () => this.viewChanged());
    this.keep.addEventListener('click', () => this.keepAsThumbnail());
  }

  // Whether the render on the overlay is of the view on screen, at the canvas's size.
  showsThisView() {
    const [w, h] = this.page.size();
    return !!this.rendered && this.rendered.width === w && this.rendered.height === h &&
      sameView(this.rendered.view, this.page.view());
  }

  // The page calls this after every frame it draws.
  viewChanged() {
    const mine = this.showsThisView();
    this.overlay.hidden = !(mine && this.compare.checked);
    this.compare.disabled = this.keep.disabled = !mine;
    this.compare.parentElement.hidden = this.keep.hidden = !this.rendered;
    if (this.rendered && !this.running) {
      this.say(mine ? `full render of this view: job ${this.rendered.jobId}, ${this.rendered.width}×${this.rendered.height}, ` +
        `${(this.rendered.times.shown / 1000).toFixed(2)} s after the click` : 'the full render is of another view');
    }
  }

  say(text) {
    this.status.textContent = text;
    this.status.hidden = !text;
  }

  offline(status, reason) {
    const note = offlineNotice(status || {}, reason);
    $('render-offline-text').textContent = note.text;
    $('render-offline-commands').textContent = note.commands;
    $('render-offline-after').textContent = 'Meanwhile the sample images are what the page shows.';
    $('render-offline').hidden = false;
    this.say('');
  }

  async render() {
    this.page.beforeRender();
    const problems = this.page.problems;
    problems.set('render', '');
    $('render-offline').hidden = true;
    const t0 = performance.now();
    const view = this.page.view();
    const [width, height] = this.page.size();
    const xml = imageJobXml({ name: 'render-view', width, height, view, ...this.page.job() }, this.page.manifest);
    this.last = { xml, state: 'sending' };
    const known = this.page.farmStatus();
    if (known && known.configured === false) return this.fail(this.offline(known, known.message));
    this.running = view;
    this.button.disabled = true;
    this.say(`rendering ${width}×${height} on the farm…`);
    try {
      const r = await farm.renderJob(xml, 'render-view.xml');
      if (r.error) {
        if (r.status === 0 || (r.status === 502 && !r.jobId)) return this.fail(this.offline(known || {}, r.error));
        return this.fail(problems.set('render', r.jobId ? r.error : `the farm refused the view: ${r.error}`));
      }
      const answered = performance.now();
      this.last = { ...this.last, jobId: r.jobId };
      const objectUrl = URL.createObjectURL(r.blob);
      const image = await loadImage(objectUrl).finally(() => URL.revokeObjectURL(objectUrl));
      if (image.naturalWidth !== width || image.naturalHeight !== height)
        return this.fail(problems.set('render', `job ${r.jobId} came back ${image.naturalWidth}×${image.naturalHeight}, not ${width}×${height}`));
      this.overlay.width = width;
      this.overlay.height = height;
      const g = this.overlay.getContext('2d');
      g.clearRect(0, 0, width, height);
      g.drawImage(image, 0, 0);
      const shown = performance.now();
      // On the page's server: submit, render (until the scheduler says done), fetch; the rest is the browser's.
      const times = { ...r.timing, request: answered - t0, draw: shown - answered, shown: shown - t0 };
      this.rendered = { view, width, height, jobId: r.jobId, url: r.url, times };
      this.last = { ...this.last, state: 'shown', times, url: r.url };
      this.compare.checked = true;
      this.running = null;
      this.button.disabled = false;
      this.viewChanged();
      this.dispatchEvent(new Event('shown'));
    } catch (e) {
      this.fail(problems.set('render', `render this view failed: ${e.message}`));
    }
  }

  fail() {
    this.running = null;
    this.button.disabled = false;
    if (this.last) this.last.state = 'failed';
    this.viewChanged();
    if (!this.rendered) this.say('');
  }

  // The render as a keyframe's thumbnail: of the keyframe of this very view,
  // or of a new one.
  keepAsThumbnail() {
    if (!this.showsThisView()) return;
    const t = document.createElement('canvas');
    t.width = THUMBNAIL_WIDTH;
    t.height = Math.round(THUMBNAIL_WIDTH * this.overlay.height / Math.max(1, this.overlay.width));
    t.getContext('2d').drawImage(this.overlay, 0, 0, t.width, t.height);
    this.dispatchEvent(new CustomEvent('keep', { detail: { view: this.rendered.view, thumbnail: t.toDataURL('image/jpeg', 0.8),
                                                           jobId: this.rendered.jobId } }));
  }
}

function loadImage(url) {
  return new Promise((resolve, reject) => {
    const image = new Image();
    image.onload = () => resolve(image);
    image.onerror = () => reject(new Error(`the render at ${url} did not load`));
    image.src = url;
  });
}
