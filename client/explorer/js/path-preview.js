// Plays the video's camera path through the sampled views: the frames the
// farm will render (animation.js, as farm/animation does) at the video's
// frame rate, each shown with the page's recolouring of the nearest sampled
// view (or the blend) at its zoom, roll, time step and colours, and the
// annotation the video's subtitle track shows at that time.

import { interpolateFrames, subtitleCues } from './animation.js';

export class PathPreview extends EventTarget {
  constructor() {
    super();
    this.frames = [];
    this.cues = [];
    this.fps = 25;
    this.index = -1;
    this.playing = false;
    this.timer = 0;
  }

  get active() {
    return this.index >= 0;
  }

  // Interpolates `keyframes` for `video` ({fps, duration}) and shows frame 0.
  load(keyframes, video) {
    this.frames = interpolateFrames(keyframes, video);
    this.cues = subtitleCues(keyframes, video);
    this.fps = video.fps;
    this.seek(0);
  }

  // The subtitle showing at time t ('' when none).
  cueAt(t) {
    const c = this.cues.find((q) => t >= q.start - 1e-9 && t < q.end - 1e-9);
    return c ? c.text : '';
  }

  seek(index) {
    this.index = Math.max(0, Math.min(this.frames.length - 1, index));
    const time = this.index / this.fps;
    this.dispatchEvent(new CustomEvent('frame', { detail: { index: this.index, frame: this.frames[this.index], time, cue: this.cueAt(time) } }));
  }

  // Plays from the current frame in real time (frames are skipped, never
  // slowed, when drawing cannot keep up).
  play() {
    if (!this.frames.length) return;
    if (this.index >= this.frames.length - 1) this.seek(0);
    this.playing = true;
    const startIndex = this.index, start = performance.now();
    const tick = () => {
      if (!this.playing) return;
      const index = startIndex + Math.floor(((performance.now() - start) / 1000) * this.fps);
      if (index !== this.index) this.seek(index);
      if (index >= this.frames.length - 1) {
        this.pause();
        this.dispatchEvent(new Event('end'));
        return;
      }
      this.timer = requestAnimationFrame(tick);
    };
    this.timer = requestAnimationFrame(tick);
    this.dispatchEvent(new Event('state'));
  }

  pause() {
    this.playing = false;
    cancelAnimationFrame(this.timer);
    this.dispatchEvent(new Event('state'));
  }

  // Leaves the preview (the page shows the user's own view again).
  stop() {
    this.pause();
    this.index = -1;
    this.dispatchEvent(new Event('stop'));
  }
}
