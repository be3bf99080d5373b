// Recolouring on the GPU (WebGL2), in two passes, so that the picture is the
// same at every display scale:
//   1. the recolour of the shown views at their own resolution, one fragment
//      per view pixel, into a texture: the arithmetic of
//      farm/samples/recolor.cpp (farm-recolor) on the texels as stored, up to
//      four views (the nearest, or its neighbours blended) added by weight;
//   2. that picture drawn to the canvas: zoom scales it about its centre,
//      roll turns it (both exactly what the farm's camera does, see
//      farm/render/camera.h), filtered bilinearly.
// The canvas at x2.5 is the 1:1 picture resampled, nothing else (interpolating
// the stored codes before recolouring would cross opacity's steep parts).
//
// A time step's strips live in texture arrays, layer g * V + v for channel
// group g of view v (V views in all, numbered across the rings): the maps,
// and each of the five kinds of version 2's depth layers in an array of its
// own; version 1's depth PNGs in an integer array, layer c * V + v for curve c.
//
// Per pixel and curve i (docs/explorer.md, "Recolouring"): its optical depth
// tau_i at the set's peak opacity (version 2: the log code; version 1: -ln(1 -
// I)), x_i = tau_i * k_i with k_i = Li_1.5(alpha_i) / Li_1.5(peak), colour
// C_i' = C_i (1 - up - down) + C_(i+1) up + C_(i-1) down. Depth order:
// every curve's run and rest as layers sorted by depth, composited front to
// back (version 1: one layer per curve at its half-opacity depth); without
// depth layers the curves are mixed evenly: C = (1 - exp(-X)) sum x_i C_i' / X.

import { LAYER_KINDS } from './manifest.js';

const MAX_BLEND = 4;
const OPAQUE_TAU_V1 = 6.2363;  // -ln(1/510): version 1's opaque byte (farm/samples/recolor_view.cpp)

// Li_1.5(a) for a in [0, 1], as farm/samples/map_coding.cpp computes it.
const ZETA = [2.6123753486854883, -1.4603545088095868, -0.20788622497735243, -0.025485201889833330,
  0.0085169287778417460, 0.0044410113354790770, -0.0030916692472157890, -0.0026714580198992158,
  0.0027467679395368660, 0.0032690395726002208, -0.0044160328730048920, -0.0066721722964666495,
  0.011146122473942827];
export function polylog15(a) {
  a = Math.min(1, Math.max(0, a));
  if (a <= 0.5) {
    let sum = 0, power = 1;
    for (let k = 1; k <= 60; ++k) {
      power *= a;
      sum += power / (k * Math.sqrt(k));
    }
    return sum;
  }
  const L = Math.log(a);
  let sum = -2 * Math.sqrt(Math.PI) * Math.sqrt(-L), term = 1;
  for (let k = 0; k < ZETA.length; ++k) {
    sum += ZETA[k] * term;
    term *= L / (k + 1);
  }
  return sum;
}
export function opacityScale(alpha, peak) {
  return alpha > 0 && peak > 0 ? polylog15(alpha) / polylog15(peak) : 0;
}

function vertexSource() {
  return `#version 300 es
void main() {
  // One triangle that covers the target.
  vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}`;
}

// Pass 1: the recolour of the shown views, one fragment per view pixel.
function recolourSource(curves, views) {
  const N = curves, V = views;
  const channel = (i) => 'rgb'[i % 3];
  const reads = [];
  for (let i = 0; i < N; ++i) {
    const layer = `${Math.floor(i / 3) * V} + view`;
    reads.push(`  c = texelFetch(uMaps, ivec3(px, ${layer}), 0).${channel(i)};`);
    reads.push(`  s[${i}].tau = tauOf(c);`);
    reads.push(`  if (uLayers) {`);
    reads.push(`    s[${i}].share = texelFetch(uShare, ivec3(px, ${layer}), 0).${channel(i)};`);
    reads.push(`    s[${i}].run = texelFetch(uRunDepth, ivec3(px, ${layer}), 0).${channel(i)};`);
    reads.push(`    s[${i}].rest = texelFetch(uRestDepth, ivec3(px, ${layer}), 0).${channel(i)};`);
    reads.push(`    s[${i}].up = texelFetch(uUp, ivec3(px, ${layer}), 0).${channel(i)};`);
    reads.push(`    s[${i}].down = texelFetch(uDown, ivec3(px, ${layer}), 0).${channel(i)};`);
    reads.push(`  }`);
  }
  return `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2DArray;
precision highp usampler2DArray;
const int N = ${N};
const int V = ${V};
uniform sampler2DArray uMaps, uShare, uRunDepth, uRestDepth, uUp, uDown;
uniform usampler2DArray uDepth16;
uniform bool uOpticalDepth;  // version 2's maps; else version 1's opacity
uniform float uTau0, uTauLog;  // the code: tau = tau0 (exp(byte / 255 * tauLog) - 1)
uniform bool uLayers;  // version 2's depth layers are bound
uniform int uMode;     // 0: mixed evenly, 1: depth order
uniform float uEven;   // colour moments of an even crossing (no layers)
uniform int uCount;
uniform int uViews[${MAX_BLEND}];
uniform float uWeights[${MAX_BLEND}];
uniform vec3 uColor[N];
uniform float uScale[N];
out vec4 outColor;

struct Curve { float tau, share, run, rest, up, down; };

float tauOf(float c) {
  float b = floor(c * 255.0 + 0.5);
  if (uOpticalDepth) return uTau0 * (exp(b / 255.0 * uTauLog) - 1.0);
  return b >= 255.0 ? ${OPAQUE_TAU_V1} : -log(1.0 - b / 255.0);
}

void samples(ivec2 px, int view, out Curve s[N]) {
  float c;
  for (int i = 0; i < N; ++i) s[i] = Curve(0.0, 1.0, 2.0, 2.0, uEven, uEven);
${reads.join('\n')}
  if (!uLayers && uMode == 1)
    for (int i = 0; i < N; ++i) {  // version 1: one layer at the half-opacity depth, none behind all
      uint code = texelFetch(uDepth16, ivec3(px, i * V + view), 0).r;
      s[i].run = code == 0u ? 2.0 : float(code - 1u) / 65534.0;
    }
}

vec3 curveColor(Curve s, int i) {
  vec3 up = uColor[min(i + 1, N - 1)], down = uColor[max(i - 1, 0)];
  return uColor[i] * (1.0 - s.up - s.down) + up * s.up + down * s.down;
}

vec3 mixed(Curve s[N]) {
  float X = 0.0;
  vec3 sum = vec3(0.0);
  for (int i = 0; i < N; ++i) {
    float x = s[i].tau * uScale[i];
    if (!(x > 0.0)) continue;
    X += x;
    sum += curveColor(s[i], i) * x;
  }
  return X > 0.0 ? clamp(sum * ((1.0 - exp(-X)) / X), 0.0, 1.0) : vec3(0.0);
}

vec3 depthOrdered(Curve s[N]) {
  float depth[2 * N], x[2 * N];
  int curve[2 * N];
  int n = 0;
  for (int i = 0; i < N; ++i) {
    float xi = s[i].tau * uScale[i];
    if (!(xi > 0.0)) continue;
    float share = clamp(s[i].share, 0.0, 1.0);
    depth[n] = s[i].run; x[n] = xi * share; curve[n] = i; ++n;
    depth[n] = s[i].rest; x[n] = xi * (1.0 - share); curve[n] = i; ++n;
  }
  int order[2 * N];
  for (int k = 0; k < n; ++k) {  // insertion sort: stable, as std::stable_sort
    int j = k - 1;
    while (j >= 0 && depth[order[j]] > depth[k]) {
      order[j + 1] = order[j];
      --j;
    }
    order[j + 1] = k;
  }
  vec3 c = vec3(0.0);
  float T = 1.0;
  for (int k = 0; k < n; ++k) {
    int l = order[k];
    float o = 1.0 - exp(-x[l]);
    c += T * o * curveColor(s[curve[l]], curve[l]);
    T *= 1.0 - o;
  }
  return clamp(c, 0.0, 1.0);
}

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);  // row 0 of this target is the views' top row, as in the strips
  vec3 c = vec3(0.0);
  for (int k = 0; k < ${MAX_BLEND}; ++k) {
    if (k >= uCount) break;
    Curve s[N];
    samples(px, uViews[k], s);
    c += uWeights[k] * (uMode == 1 ? depthOrdered(s) : mixed(s));
  }
  outColor = vec4(c, 1.0);
}`;
}

// Pass 2: the recoloured views on the canvas.
function displaySource() {
  return `#version 300 es
precision highp float;
uniform sampler2D uView;
uniform vec2 uCanvas;
uniform vec2 uImage;
uniform float uScale;
uniform vec2 uRot;
out vec4 outColor;
void main() {
  vec2 q = gl_FragCoord.xy - 0.5 * uCanvas;
  vec2 r = vec2(uRot.x * q.x - uRot.y * q.y, uRot.y * q.x + uRot.x * q.y);
  vec2 p = vec2(r.x / uScale + 0.5 * uImage.x, 0.5 * uImage.y - r.y / uScale);  // view pixels, y down
  if (p.x < 0.0 || p.y < 0.0 || p.x >= uImage.x || p.y >= uImage.y) {
    outColor = vec4(0.0, 0.0, 0.0, 1.0);
    return;
  }
  outColor = vec4(texture(uView, p / uImage).rgb, 1.0);
}`;
}

function compile(gl, type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(`shader: ${gl.getShaderInfoLog(s)}`);
  return s;
}

function program(gl, fragment, uniforms) {
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, vertexSource()));
  gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, fragment));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`shader link: ${gl.getProgramInfoLog(p)}`);
  const u = {};
  for (const name of uniforms) u[name] = gl.getUniformLocation(p, name);
  return { program: p, u };
}

function hexToRgb(hex) {
  const v = parseInt(hex.slice(1), 16);
  return [((v >> 16) & 255) / 255, ((v >> 8) & 255) / 255, (v & 255) / 255];
}

const SAMPLERS = ['uMaps', 'uShare', 'uRunDepth', 'uRestDepth', 'uUp', 'uDown', 'uDepth16'];

export class Renderer {
  constructor(canvas, manifest, { gpuBudgetBytes = 512 * 1024 * 1024 } = {}) {
    const gl = canvas.getContext('webgl2', { preserveDrawingBuffer: true, antialias: false, alpha: false, premultipliedAlpha: false });
    if (!gl) throw new Error('this browser gives no WebGL2 context; the explorer needs WebGL2');
    this.gl = gl;
    this.canvas = canvas;
    this.manifest = manifest;
    const V = manifest.views.length;
    const maxLayers = gl.getParameter(gl.MAX_ARRAY_TEXTURE_LAYERS);
    const layers = Math.max(manifest.groups, manifest.depth && !manifest.layers ? manifest.curves : 0) * V;
    if (layers > maxLayers)
      throw new Error(`this set needs ${layers} texture layers per time step; this GPU allows ${maxLayers}`);
    const maxSize = gl.getParameter(gl.MAX_TEXTURE_SIZE);
    if (manifest.width > maxSize || manifest.height > maxSize)
      throw new Error(`views of ${manifest.width}x${manifest.height} exceed this GPU's ${maxSize} texture size`);
    this.recolour = program(gl, recolourSource(manifest.curves, V),
      [...SAMPLERS, 'uOpticalDepth', 'uTau0', 'uTauLog', 'uLayers', 'uMode', 'uEven', 'uCount', 'uViews', 'uWeights',
        'uColor', 'uScale']);
    this.display = program(gl, displaySource(), ['uView', 'uCanvas', 'uImage', 'uScale', 'uRot']);
    this.vao = gl.createVertexArray();
    this.steps = new Map();  // slot -> {maps, layers, depth, used}
    const kinds = manifest.layers ? 1 + LAYER_KINDS.length : 1;
    this.bytesPerStep = manifest.width * manifest.height * V *
      (4 * manifest.groups * kinds + (manifest.depth && !manifest.layers ? 2 * manifest.curves : 0));
    this.maxSteps = Math.max(2, Math.floor(gpuBudgetBytes / Math.max(1, this.bytesPerStep)));
    this.clock = 0;
    // 1-layer textures for what a set does not have (every sampler must be bound).
    this.none = this.makeArray(gl.RGBA8, 1, 1, 1, gl.NEAREST);
    this.noDepth = this.makeArray(gl.R16UI, 1, 1, 1, gl.NEAREST);
    // The views recoloured at their resolution (pass 1's target, pass 2's source).
    this.view = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, this.view);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA8, manifest.width, manifest.height);
    for (const [k, v] of [[gl.TEXTURE_MIN_FILTER, gl.LINEAR], [gl.TEXTURE_MAG_FILTER, gl.LINEAR],
      [gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE], [gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE]])
      gl.texParameteri(gl.TEXTURE_2D, k, v);
    this.framebuffer = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.framebuffer);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, this.view, 0);
    if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE)
      throw new Error('WebGL2 cannot render into an RGBA8 texture here');
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  }

  makeArray(format, width, height, layers, filter) {
    const gl = this.gl;
    const t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, t);
    gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, format, width, height, layers);
    gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MIN_FILTER, filter);
    gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MAG_FILTER, filter);
    gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    return t;
  }

  has(slot) {
    return this.steps.has(slot);
  }

  // Strips (one ImageBitmap per group and ring) into an array, each view into its layer.
  uploadStrips(target, decoded, stripsOf) {
    const gl = this.gl, m = this.manifest, V = m.views.length;
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, target);
    for (const r of decoded) {
      stripsOf(r).forEach((bitmap, g) => {
        const needW = Math.max(...r.ring.rects.map((rc) => rc.x + rc.width));
        const needH = Math.max(...r.ring.rects.map((rc) => rc.y + rc.height));
        if (bitmap.width < needW || bitmap.height < needH)
          throw new Error(`a strip of ring ${r.ring.index} is ${bitmap.width}x${bitmap.height}, its views need ${needW}x${needH}`);
        r.ring.rects.forEach((rc, v) => {
          gl.pixelStorei(gl.UNPACK_SKIP_PIXELS, rc.x);
          gl.pixelStorei(gl.UNPACK_SKIP_ROWS, rc.y);
          gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, g * V + r.ring.first + v, m.width, m.height, 1, gl.RGBA, gl.UNSIGNED_BYTE, bitmap);
        });
        bitmap.close();
      });
    }
  }

  // Uploads a decoded time step (StripLoader.decode).
  upload(slot, decoded) {
    const gl = this.gl, m = this.manifest, V = m.views.length;
    while (this.steps.size >= this.maxSteps) this.evictOldest();
    gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
    // Texels as stored: every read is a texelFetch of pass 1.
    const maps = this.makeArray(gl.RGBA8, m.width, m.height, m.groups * V, gl.NEAREST);
    this.uploadStrips(maps, decoded, (r) => r.groups);
    const layers = [];
    if (m.layers)
      LAYER_KINDS.forEach((_, k) => {
        const t = this.makeArray(gl.RGBA8, m.width, m.height, m.groups * V, gl.NEAREST);
        this.uploadStrips(t, decoded, (r) => r.layers[k]);
        layers.push(t);
      });
    let depth = null;
    if (m.depth && !m.layers) {
      depth = this.makeArray(gl.R16UI, m.width, m.height, m.curves * V, gl.NEAREST);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 2);
      for (const r of decoded) {
        r.depth.forEach((img, c) => {
          gl.pixelStorei(gl.UNPACK_ROW_LENGTH, img.width);
          r.ring.rects.forEach((rc, v) => {
            gl.pixelStorei(gl.UNPACK_SKIP_PIXELS, rc.x);
            gl.pixelStorei(gl.UNPACK_SKIP_ROWS, rc.y);
            gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, c * V + r.ring.first + v, m.width, m.height, 1,
                             gl.RED_INTEGER, gl.UNSIGNED_SHORT, img.data);
          });
        });
      }
      gl.pixelStorei(gl.UNPACK_ROW_LENGTH, 0);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 4);
    }
    gl.pixelStorei(gl.UNPACK_SKIP_PIXELS, 0);
    gl.pixelStorei(gl.UNPACK_SKIP_ROWS, 0);
    const error = gl.getError();
    if (error !== gl.NO_ERROR) {
      for (const t of [maps, ...layers, depth]) if (t) gl.deleteTexture(t);
      throw new Error(`WebGL error ${error} while uploading time step ${m.timesteps[slot]}`);
    }
    this.steps.set(slot, { maps, layers, depth, used: ++this.clock });
  }

  evictOldest() {
    let oldest = null;
    for (const [slot, s] of this.steps) if (oldest === null || s.used < this.steps.get(oldest).used) oldest = slot;
    if (oldest === null) return;
    const s = this.steps.get(oldest);
    for (const t of [s.maps, ...s.layers, s.depth]) if (t) this.gl.deleteTexture(t);
    this.steps.delete(oldest);
  }

  // Fits the drawing buffer to the canvas's size on screen.
  resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(this.canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(this.canvas.clientHeight * dpr));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
  }

  // views: [{index (global view number), weight}]; ranges: [{color '#rrggbb', alpha}] per curve.
  draw({ slot, views, ranges, depthOrder, zoom, roll }) {
    const gl = this.gl, m = this.manifest;
    this.resize();
    const step = this.steps.get(slot);
    if (!step) {
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      gl.viewport(0, 0, this.canvas.width, this.canvas.height);
      gl.clearColor(0, 0, 0, 1);
      gl.clear(gl.COLOR_BUFFER_BIT);
      return false;
    }
    step.used = ++this.clock;
    gl.bindVertexArray(this.vao);

    // Pass 1: the views recoloured at their resolution.
    const r = this.recolour;
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.framebuffer);
    gl.viewport(0, 0, m.width, m.height);
    gl.useProgram(r.program);
    const textures = [step.maps, ...(step.layers.length ? step.layers : LAYER_KINDS.map(() => this.none))];
    textures.forEach((t, unit) => {
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(gl.TEXTURE_2D_ARRAY, t);
      gl.uniform1i(r.u[SAMPLERS[unit]], unit);
    });
    gl.activeTexture(gl.TEXTURE0 + 6);
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, step.depth || this.noDepth);
    gl.uniform1i(r.u.uDepth16, 6);
    const code = m.opticalDepth;
    gl.uniform1i(r.u.uOpticalDepth, code ? 1 : 0);
    gl.uniform1f(r.u.uTau0, code ? code.tau0 : 0);
    gl.uniform1f(r.u.uTauLog, code ? Math.log1p(code.tauMax / code.tau0) : 0);
    gl.uniform1i(r.u.uLayers, step.layers.length ? 1 : 0);
    gl.uniform1i(r.u.uMode, depthOrder && m.depth ? 1 : 0);
    gl.uniform1f(r.u.uEven, (m.sigma * (m.curves + 1)) / Math.sqrt(2 * Math.PI));
    const ids = new Int32Array(MAX_BLEND), weights = new Float32Array(MAX_BLEND);
    views.slice(0, MAX_BLEND).forEach((v, k) => {
      ids[k] = v.index;
      weights[k] = v.weight;
    });
    gl.uniform1i(r.u.uCount, Math.min(views.length, MAX_BLEND));
    gl.uniform1iv(r.u.uViews, ids);
    gl.uniform1fv(r.u.uWeights, weights);
    gl.uniform3fv(r.u.uColor, new Float32Array(ranges.flatMap((x) => hexToRgb(x.color))));
    gl.uniform1fv(r.u.uScale, new Float32Array(ranges.map((x) => opacityScale(x.alpha, m.peakOpacity))));
    gl.drawArrays(gl.TRIANGLES, 0, 3);

    // Pass 2: onto the canvas.
    const d = this.display;
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.useProgram(d.program);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.view);
    gl.uniform1i(d.u.uView, 0);
    gl.uniform2f(d.u.uCanvas, this.canvas.width, this.canvas.height);
    gl.uniform2f(d.u.uImage, m.width, m.height);
    gl.uniform1f(d.u.uScale, Math.min(this.canvas.width / m.width, this.canvas.height / m.height) * zoom);
    const a = (-roll * Math.PI) / 180;
    gl.uniform2f(d.u.uRot, Math.cos(a), Math.sin(a));
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    return true;
  }
}
