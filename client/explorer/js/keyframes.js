// The keyframe list (thesis 6.2.2): thumbnails of the views collected, each
// with its annotation (the video's subtitle from that keyframe on), its
// timing (hold, transition, easing: docs/job-format.md "Keyframe timing")
// and its roll; shown again, set anew from the current view, deleted, or
// dragged by its handle to another place (pointer events, so mouse, pen and
// touch alike; the arrow buttons do the same from the keyboard).

import { EASINGS, num } from './job-xml.js';

// Whether two views (as a keyframe stores them: camera, zoom, roll, time
// step, colours and opacities) are the same view. The one notion of it: a
// keyframe of this view, and a full render of this view, both ask this.
export function sameView(a, b) {
  const near = (x, y) => Math.abs(x - y) < 1e-9;
  return ['azimuth', 'zenith', 'zoom', 'roll', 'time'].every((f) => near(a[f], b[f])) &&
    a.ranges.length === b.ranges.length &&
    a.ranges.every((r, i) => r.index === b.ranges[i].index && r.color === b.ranges[i].color && near(r.alpha, b.ranges[i].alpha));
}

export class KeyframeList extends EventTarget {
  // `context` (context.js) says a keyframe's time in the data's terms.
  constructor(list, count, context) {
    super();
    this.list = list;
    this.count = count;
    this.context = context;
    this.keyframes = [];
    this.selected = -1;
    this.warnings = [];
    this.playing = -1;
    this.render();
  }

  changed() {
    this.dispatchEvent(new Event('change'));
  }

  add(k) {
    this.keyframes.push(k);
    this.selected = this.keyframes.length - 1;
    this.render();
    this.changed();
  }

  replaceAll(keyframes) {
    this.keyframes = keyframes;
    this.selected = -1;
    this.render();
    this.changed();
  }

  remove(i) {
    this.keyframes.splice(i, 1);
    if (this.selected >= this.keyframes.length) this.selected = this.keyframes.length - 1;
    this.render();
    this.changed();
  }

  move(from, to) {
    if (to < 0 || to >= this.keyframes.length || from === to) return;
    const [k] = this.keyframes.splice(from, 1);
    this.keyframes.splice(to, 0, k);
    this.selected = to;
    this.render();
    this.changed();
  }

  update(i, change) {
    Object.assign(this.keyframes[i], change);
    this.render();
    this.changed();
  }

  summary(k) {
    const time = this.context ? this.context.stepText(k.time) : `step ${num(k.time, 2)}`;
    return `az ${num(k.azimuth, 1)}° zen ${num(k.zenith, 1)}° ×${Number(k.zoom).toFixed(2)} · ${time}`;
  }

  render() {
    this.list.replaceChildren();
    this.count.textContent = `${this.keyframes.length} keyframe${this.keyframes.length === 1 ? '' : 's'}`;
    this.keyframes.forEach((k, i) => this.list.append(this.item(k, i)));
    this.showWarnings();
  }

  // A warning per keyframe ('' for none), shown in place: the list is not
  // drawn again, so typing in an annotation keeps its focus.
  setWarnings(warnings) {
    this.warnings = warnings;
    this.showWarnings();
  }

  showWarnings() {
    this.list.querySelectorAll('li.keyframe').forEach((li) => {
      const w = li.querySelector('.warning');
      w.textContent = this.warnings[Number(li.dataset.index)] || '';
      w.hidden = !w.textContent;
    });
  }

  // The keyframe whose segment the path preview plays (-1: none).
  setPlaying(i) {
    this.playing = i;
    this.list.querySelectorAll('li.keyframe').forEach((li) => li.classList.toggle('playing', Number(li.dataset.index) === i));
  }

  item(k, i) {
    const li = document.createElement('li');
    li.className = 'keyframe' + (i === this.selected ? ' selected' : '');
    li.dataset.index = i;
    const handle = document.createElement('span');
    handle.className = 'handle';
    handle.textContent = '⠿';
    handle.title = 'drag to reorder';
    this.dragBehaviour(handle, li, i);
    const img = document.createElement('img');
    img.alt = `keyframe ${i + 1}`;
    if (k.thumbnail) img.src = k.thumbnail;
    img.title = k.thumbnailJob ? `the farm's full render of this view (job ${k.thumbnailJob})` : 'the sample image of this view';
    const summary = document.createElement('div');
    summary.className = 'summary';
    const title = document.createElement('b');
    title.textContent = `#${i + 1}`;
    const text = document.createElement('span');
    text.className = 'camera';
    text.textContent = this.summary(k);
    const actions = document.createElement('span');
    actions.className = 'actions';
    const button = (cls, label, tip, onClick) => {
      const b = document.createElement('button');
      b.type = 'button';
      b.className = cls;
      b.textContent = label;
      b.title = tip;
      b.addEventListener('click', onClick);
      actions.append(b);
      return b;
    };
    button('up', '↑', 'move up', () => this.move(i, i - 1)).disabled = i === 0;
    button('down', '↓', 'move down', () => this.move(i, i + 1)).disabled = i === this.keyframes.length - 1;
    button('goto', 'show', 'show this keyframe in the view', () => {
      this.selected = i;
      this.render();
      this.dispatchEvent(new CustomEvent('goto', { detail: i }));
    });
    button('update', 'set', 'set this keyframe to the current view, time and colours', () =>
      this.dispatchEvent(new CustomEvent('set-from-view', { detail: i })));
    button('delete', '✕', 'delete this keyframe', () => this.remove(i));
    summary.append(title, text, actions);

    const annotation = document.createElement('input');
    annotation.type = 'text';
    annotation.className = 'annotation';
    annotation.placeholder = 'annotation (the subtitle from here on)';
    annotation.value = k.annotation || '';
    annotation.addEventListener('input', () => {
      k.annotation = annotation.value;
      this.changed();
    });

    const timing = document.createElement('div');
    timing.className = 'timing';
    const field = (label, cls, value, attrs, onInput) => {
      const l = document.createElement('label');
      l.textContent = label + ' ';
      const input = document.createElement('input');
      input.type = 'number';
      input.className = cls;
      Object.assign(input, attrs);
      input.value = value;
      input.addEventListener('input', () => onInput(input.value));
      l.append(input);
      timing.append(l);
      return input;
    };
    field('hold', 'hold', k.hold, { min: 0, max: 36000, step: 0.5 }, (v) => {
      k.hold = v === '' ? 0 : Number(v);
      this.changed();
    });
    field('transition', 'transition', k.transition ?? '', { min: 0, max: 36000, step: 0.5, placeholder: 'auto' }, (v) => {
      k.transition = v === '' ? null : Number(v);
      this.changed();
    });
    const easing = document.createElement('select');
    easing.className = 'easing';
    easing.title = 'easing of the segment that leaves this keyframe';
    for (const e of EASINGS) easing.append(new Option(e, e, false, e === k.interpolation));
    easing.addEventListener('change', () => {
      k.interpolation = easing.value;
      this.changed();
    });
    timing.append(easing);
    field('roll', 'roll', k.roll, { min: -180, max: 180, step: 5 }, (v) => {
      k.roll = v === '' ? 0 : Math.max(-180, Math.min(180, Number(v)));
      this.changed();
    });
    const warning = document.createElement('div');
    warning.className = 'warning';
    warning.setAttribute('role', 'status');
    warning.hidden = true;
    li.append(handle, img, summary, annotation, timing, warning);
    if (i === this.playing) li.classList.add('playing');
    li.addEventListener('click', (e) => {
      if (e.target === li || e.target === img) {
        this.selected = i;
        this.render();
      }
    });
    return li;
  }

  // Reordering by dragging the handle: the item goes where the pointer is
  // let go, between the items whose middles it lies between.
  dragBehaviour(handle, li, from) {
    handle.addEventListener('pointerdown', (down) => {
      down.preventDefault();
      handle.setPointerCapture(down.pointerId);
      li.classList.add('dragging');
      const marker = document.createElement('li');
      marker.className = 'drop-marker';
      // The others in order; the new place is the number of them above the pointer.
      const others = () => [...this.list.querySelectorAll('.keyframe')].filter((x) => Number(x.dataset.index) !== from);
      const target = (y) => others().filter((x) => {
        const r = x.getBoundingClientRect();
        return y > r.top + r.height / 2;
      }).length;
      const move = (e) => {
        const rest = others();
        this.list.insertBefore(marker, rest[target(e.clientY)] || null);
      };
      const up = (e) => {
        handle.removeEventListener('pointermove', move);
        handle.removeEventListener('pointerup', up);
        handle.removeEventListener('pointercancel', up);
        marker.remove();
        li.classList.remove('dragging');
        if (e.type === 'pointerup') this.move(from, target(e.clientY));
      };
      handle.addEventListener('pointermove', move);
      handle.addEventListener('pointerup', up);
      handle.addEventListener('pointercancel', up);
    });
  }
}
