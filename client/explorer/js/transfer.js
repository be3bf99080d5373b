// The transfer-function widget (thesis 6.4.5): one control per subrange, a
// colour button for C_i and a vertical slider for alpha_i, and a plot of what
// the farm will render with them: each curve alpha_i * exp(-(x - c_i)^2 / 2 sigma^2)
// in its colour, and their clamped sum alpha_TF(x) (docs/design.md).

export class TransferWidget extends EventTarget {
  constructor(container, plot, manifest) {
    super();
    this.manifest = manifest;
    this.plot = plot;
    this.ranges = manifest.initial.map((r) => ({ ...r }));
    this.inputs = [];
    container.replaceChildren();
    for (let i = 0; i < manifest.curves; ++i) {
      const box = document.createElement('div');
      box.className = 'curve';
      box.dataset.curve = i;
      const color = document.createElement('input');
      color.type = 'color';
      color.className = 'curve-color';
      color.title = `colour of subrange ${i} (centre ${manifest.centres[i].toFixed(3)})`;
      const alpha = document.createElement('input');
      alpha.type = 'range';
      alpha.className = 'curve-alpha';
      alpha.min = '0';
      alpha.max = '1';
      alpha.step = '0.01';
      alpha.title = `opacity of subrange ${i}`;
      alpha.setAttribute('aria-label', `opacity of subrange ${i}`);
      const value = document.createElement('span');
      value.className = 'value';
      const label = document.createElement('span');
      label.textContent = `#${i}`;
      color.addEventListener('input', () => this.set(i, { color: color.value }));
      alpha.addEventListener('input', () => this.set(i, { alpha: Number(alpha.value) }));
      box.append(label, color, alpha, value);
      container.append(box);
      this.inputs.push({ color, alpha, value });
    }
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
    const c = this.plot, g = c.getContext('2d');
    const w = c.width, h = c.height, m = this.manifest;
    g.clearRect(0, 0, w, h);
    g.strokeStyle = '#33373d';
    g.beginPath();
    g.moveTo(0, h - 0.5);
    g.lineTo(w, h - 0.5);
    g.stroke();
    const curve = (i, x) => this.ranges[i].alpha * Math.exp(-((x - m.centres[i]) ** 2) / (2 * m.sigma * m.sigma));
    for (let i = 0; i < m.curves; ++i) {
      g.fillStyle = this.ranges[i].color + '99';
      g.beginPath();
      g.moveTo(0, h);
      for (let px = 0; px <= w; ++px) g.lineTo(px, h - curve(i, px / w) * (h - 4));
      g.lineTo(w, h);
      g.fill();
    }
    g.strokeStyle = '#ffffff';
    g.lineWidth = 1.5;
    g.beginPath();
    for (let px = 0; px <= w; ++px) {
      let sum = 0;
      for (let i = 0; i < m.curves; ++i) sum += curve(i, px / w);
      const y = h - Math.min(1, sum) * (h - 4);
      if (px === 0) g.moveTo(px, y);
      else g.lineTo(px, y);
    }
    g.stroke();
  }
}
