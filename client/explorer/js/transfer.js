// The transfer-function widget (thesis 6.4.5): one control per subrange, a
// colour button for C_i and a vertical slider for alpha_i, each with the data
// values it covers, and a plot over the data values of what the farm renders
// with them: each curve alpha_i * exp(-(x - c_i)^2 / 2 sigma^2) in its
// colour, and their clamped sum alpha_TF(x) (docs/design.md), with the
// variable's values on its axis (context.js).

const AXIS = 18;  // CSS pixels under the curves for the axis labels

export class TransferWidget extends EventTarget {
  constructor(container, plot, manifest, context) {
    super();
    this.manifest = manifest;
    this.context = context;
    this.plot = plot;
    this.ranges = manifest.initial.map((r) => ({ ...r }));
    this.inputs = [];
    container.replaceChildren();
    for (let i = 0; i < manifest.curves; ++i) {
      const box = document.createElement('div');
      box.className = 'curve';
      box.dataset.curve = i;
      const what = `subrange ${i}: ${context.variableLabel()} ${context.intervalText(i)} (centre ${context.format(context.valueAt(manifest.centres[i]))})`;
      box.title = what;
      const interval = document.createElement('span');
      interval.className = 'interval';
      interval.textContent = context.intervalText(i);
      const color = document.createElement('input');
      color.type = 'color';
      color.className = 'curve-color';
      color.title = `colour of ${what}`;
      const alpha = document.createElement('input');
      alpha.type = 'range';
      alpha.className = 'curve-alpha';
      alpha.min = '0';
      alpha.max = '1';
      alpha.step = '0.01';
      alpha.title = `opacity of ${what}`;
      alpha.setAttribute('aria-label', `opacity of subrange ${i}`);
      const value = document.createElement('span');
      value.className = 'value';
      color.addEventListener('input', () => this.set(i, { color: color.value }));
      alpha.addEventListener('input', () => this.set(i, { alpha: Number(alpha.value) }));
      const controls = document.createElement('div');
      controls.className = 'controls';
      controls.append(color, alpha);
      box.append(interval, controls, value);
      container.append(box);
      this.inputs.push({ color, alpha, value });
    }
    new ResizeObserver(() => this.draw()).observe(plot);
    this.sync();
  }

  set(i, change) {
    Object.assign(this.ranges[i], change);
    this.sync();
    this.dispatchEvent(new Event('change'));
  }

  // All ranges at once (a keyframe shown again, an import).
  setAll(ranges) {
    this.ranges = ranges.map((r) => ({ index: r.index, color: r.color, alpha: r.alpha }));
    this.sync();
    this.dispatchEvent(new Event('change'));
  }

  values() {
    return this.ranges.map((r) => ({ ...r }));
  }

  sync() {
    this.ranges.forEach((r, i) => {
      const { color, alpha, value } = this.inputs[i];
      color.value = r.color;
      alpha.value = String(r.alpha);
      value.textContent = r.alpha.toFixed(2);
    });
    this.draw();
  }

  draw() {
    const c = this.plot, m = this.manifest;
    const dpr = window.devicePixelRatio || 1;
    const cssW = Math.max(1, c.clientWidth), cssH = Math.max(1, c.clientHeight);
    if (c.width !== Math.round(cssW * dpr) || c.height !== Math.round(cssH * dpr)) {
      c.width = Math.round(cssW * dpr);
      c.height = Math.round(cssH * dpr);
    }
    const g = c.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    const w = cssW, h = cssH - AXIS, top = 3;
    g.clearRect(0, 0, cssW, cssH);
    const y = (opacity) => h - opacity * (h - top);
    // The axis: the variable's values.
    g.strokeStyle = '#4a4f57';
    g.fillStyle = '#9aa0a6';
    g.font = '10px system-ui, sans-serif';
    g.textBaseline = 'top';
    g.beginPath();
    g.moveTo(0, h + 0.5);
    g.lineTo(w, h + 0.5);
    this.drawnTicks = this.context.ticks(Math.max(2, Math.floor(w / 70)));  // (the browser tests read them)
    for (const t of this.drawnTicks) {
      const x = Math.round(t.x * (w - 1)) + 0.5;
      g.moveTo(x, h);
      g.lineTo(x, h + 4);
      g.textAlign = t.x < 0.02 ? 'left' : t.x > 0.98 ? 'right' : 'center';
      g.fillText(t.text, x, h + 5);
    }
    g.stroke();
    const curve = (i, x) => this.ranges[i].alpha * Math.exp(-((x - m.centres[i]) ** 2) / (2 * m.sigma * m.sigma));
    for (let i = 0; i < m.curves; ++i) {
      g.fillStyle = this.ranges[i].color + '99';
      g.beginPath();
      g.moveTo(0, h);
      for (let px = 0; px <= w; ++px) g.lineTo(px, y(curve(i, px / w)));
      g.lineTo(w, h);
      g.fill();
    }
    g.strokeStyle = '#ffffff';
    g.lineWidth = 1.5;
    g.beginPath();
    for (let px = 0; px <= w; ++px) {
      let sum = 0;
      for (let i = 0; i < m.curves; ++i) sum += curve(i, px / w);
      if (px === 0) g.moveTo(px, y(Math.min(1, sum)));
      else g.lineTo(px, y(Math.min(1, sum)));
    }
    g.stroke();
    g.lineWidth = 1;
  }
}
