// What is wrong, said next to the control that can fix it: each place is an
// element [data-problem=KEY] beside its control (index.html), and the
// controls it concerns are marked aria-invalid while it stands. Whoever finds
// the problem sets it again, with '' once it is fixed, so that nothing stays
// after it no longer holds.

export class Problems {
  constructor(root = document) {
    this.root = root;
    this.controls = new Map();  // key -> the elements it marks
  }

  element(key) {
    const e = this.root.querySelector(`[data-problem="${key}"]`);
    if (!e) throw new Error(`no place for the problem "${key}"`);
    return e;
  }

  // The controls a key marks as invalid while it has a text.
  mark(key, ...elements) {
    this.controls.set(key, elements);
    return this;
  }

  set(key, text) {
    const e = this.element(key);
    e.textContent = text || '';
    e.hidden = !text;
    for (const c of this.controls.get(key) || []) {
      if (text) c.setAttribute('aria-invalid', 'true');
      else c.removeAttribute('aria-invalid');
    }
  }

  text(key) {
    return this.element(key).textContent;
  }

  // Every problem standing now, by key (the browser tests read it).
  all() {
    const out = {};
    for (const e of this.root.querySelectorAll('[data-problem]')) if (!e.hidden && e.textContent) out[e.dataset.problem] = e.textContent;
    return out;
  }
}
