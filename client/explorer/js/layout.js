// The image's size: the largest square that leaves room, within the window,
// for the header, the controls under the image and a side column of at
// least SIDE_MIN pixels; so at any window size the image, the time slider
// and the transfer function are on screen together, and the image grows with
// the window. The CSS (explorer.css) lays out the rest around --stage.

const SIDE_MIN = 340;     // CSS pixels of the side column at the least
const STAGE_MIN = 160;
const GAPS = 12 * 3 + 2;  // main's padding and gap (explorer.css), plus rounding

export function stageSize(view, sizes) {
  const byHeight = view.height - sizes.header - sizes.below - sizes.padding;
  const byWidth = view.width - SIDE_MIN - GAPS;
  return Math.max(STAGE_MIN, Math.floor(Math.min(byHeight, byWidth)));
}

// Sets --stage now and whenever the window (or what sits under the image) changes size.
export function keepStageFitted(root = document.documentElement) {
  const header = document.querySelector('header');
  const message = document.getElementById('message');
  const below = document.getElementById('below-stage');
  const main = document.querySelector('main');
  const fit = () => {
    // Twice: the controls under the image wrap by its width.
    for (let i = 0; i < 2; ++i) {
      const style = getComputedStyle(main);
      const size = stageSize({ width: root.clientWidth, height: root.clientHeight }, {
        header: header.offsetHeight + (message.hidden ? 0 : message.offsetHeight + 16),
        below: below.offsetHeight,
        padding: parseFloat(style.paddingTop) + parseFloat(style.paddingBottom) + 2,
      });
      root.style.setProperty('--stage', `${size}px`);
    }
  };
  fit();
  window.addEventListener('resize', fit);
  new ResizeObserver(fit).observe(below);
  return fit;
}
