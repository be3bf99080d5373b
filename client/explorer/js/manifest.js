// The sample set's manifest.json (farm/samples/manifest.h, docs/explorer.md):
// read, checked for what this page relies on, and given the page's shape:
// every view numbered across the rings (the layer of a view in the GPU's
// texture arrays). Versions 1 (opacity maps at peak 1, a 16-bit depth PNG per
// curve) and 2 (optical-depth maps at peak 0.5, five kinds of layer strip).

// The kinds of depth layer of version 2, in their order (farm/samples/depth_layers.h).
export const LAYER_KINDS = ['run-share', 'run-depth', 'rest-depth', 'colour-up', 'colour-down'];

export class ManifestError extends Error {}

function need(cond, what) {
  if (!cond) throw new ManifestError(`manifest.json: ${what}`);
}

// The farm's default palette (farm/transfer/transfer_function.cpp,
// defaultCurveColor): for sets written before the manifest listed each
// curve's defaultColor.
function defaultCurveColor(i, n) {
  const ramp = [[0.267, 0.005, 0.329], [0.230, 0.322, 0.546], [0.128, 0.567, 0.551], [0.369, 0.789, 0.383], [0.993, 0.906, 0.144]];
  const t = n > 1 ? (i / (n - 1)) * 4 : 2;
  const k = Math.min(Math.floor(t), 3), f = t - k;
  const byte = (v) => Math.floor(Math.min(1, Math.max(0, v)) * 255 + 0.5);
  return '#' + ramp[k].map((a, c) => byte(a * (1 - f) + ramp[k + 1][c] * f).toString(16).padStart(2, '0')).join('');
}

export async function loadManifest(url) {
  let response;
  try {
    response = await fetch(url, { cache: 'no-cache' });
  } catch (e) {
    throw new ManifestError(`cannot load ${url}: ${e.message}`);
  }
  if (!response.ok) throw new ManifestError(`cannot load ${url}: HTTP ${response.status}`);
  let json;
  try {
    json = await response.json();
  } catch (e) {
    throw new ManifestError(`manifest.json is not valid JSON: ${e.message}`);
  }
  return shapeManifest(json);
}

export function shapeManifest(m) {
  need(m && m.format === 'volfarm-samples', 'format must be "volfarm-samples"');
  need(m.version === 1 || m.version === 2, `version ${m.version}; this page knows versions 1 and 2`);
  const width = m.image?.width, height = m.image?.height;
  need(Number.isInteger(width) && Number.isInteger(height) && width > 0 && height > 0, 'image width and height');
  const curves = m.curves?.count;
  need(Number.isInteger(curves) && curves >= 1, 'curves.count');
  need(Array.isArray(m.curves.list) && m.curves.list.length === curves, 'curves.list has one entry per curve');
  need(Array.isArray(m.timesteps) && m.timesteps.length > 0, 'timesteps');
  need(Array.isArray(m.rings) && m.rings.length > 0, 'rings');
  const groups = Math.ceil(curves / 3);
  const depth = !!m.depthLayers;
  const layers = depth && m.version >= 2;  // version 2's five kinds; version 1: one depth per curve
  const peakOpacity = m.curves.peakOpacity ?? 1;
  need(peakOpacity > 0 && peakOpacity <= 1, 'curves.peakOpacity in (0, 1]');
  let opticalDepth = null;  // version 1: the maps are opacity
  if (m.version >= 2) {
    const c = m.curves.opticalDepthCode;
    need(c && c.tau0 > 0 && c.tauMax > c.tau0, 'curves.opticalDepthCode {tau0, tauMax}');
    opticalDepth = { tau0: c.tau0, tauMax: c.tauMax };
  }
  if (layers) need(Array.isArray(m.depthLayers.kinds) && LAYER_KINDS.every((k, i) => m.depthLayers.kinds[i] === k),
                   `depthLayers.kinds must be ${LAYER_KINDS.join(', ')}`);
  const rings = [];
  const views = [];
  for (const [ri, r] of m.rings.entries()) {
    need(Array.isArray(r.views) && r.views.length > 0, `rings[${ri}].views`);
    need(Array.isArray(r.files) && r.files.length === m.timesteps.length, `rings[${ri}].files has one entry per time step`);
    const ring = { index: r.index, zenith: r.zenith, azimuths: [], rects: [], first: views.length, files: r.files };
    for (const [vi, v] of r.views.entries()) {
      need(v.width === width && v.height === height, `rings[${ri}].views[${vi}] is ${v.width}x${v.height}, not the image size ${width}x${height}`);
      ring.azimuths.push(v.azimuth);
      ring.rects.push({ x: v.x, y: v.y, width: v.width, height: v.height });
      views.push({ ring: rings.length, view: vi, azimuth: v.azimuth, zenith: r.zenith });
    }
    for (const [ti, f] of r.files.entries()) {
      need(Array.isArray(f.curveGroups) && f.curveGroups.length === groups, `rings[${ri}].files[${ti}].curveGroups`);
      if (depth && !layers) need(Array.isArray(f.depth) && f.depth.length === curves, `rings[${ri}].files[${ti}].depth`);
      if (layers)
        for (const k of LAYER_KINDS)
          need(Array.isArray(f.layers?.[k]) && f.layers[k].length === groups, `rings[${ri}].files[${ti}].layers.${k}`);
    }
    rings.push(ring);
  }
  const palette = m.curves.list.map((c, i) => c.defaultColor || defaultCurveColor(i, curves));
  // The first colours and opacities: the samples job's keyframe when it had
  // one (its colour strips), else every curve at 0.5 in the default palette,
  // as a video keyframe without ranges.
  let initial = palette.map((color, index) => ({ index, color, alpha: 0.5 }));
  if (m.colorStrips && Array.isArray(m.colorStrips.ranges) && m.colorStrips.ranges.length === curves)
    initial = m.colorStrips.ranges.map((r) => ({ index: r.index, color: r.color, alpha: r.alpha }));
  return {
    raw: m,
    job: m.job,
    dataset: m.dataset,
    width,
    height,
    curves,
    groups,
    sigma: m.curves.sigma,
    centres: m.curves.list.map((c) => c.centre),
    palette,
    initial,
    timesteps: m.timesteps,
    datasetTimesteps: m.dataset?.timesteps ?? m.timesteps.length,
    version: m.version,
    peakOpacity,
    opticalDepth,
    depth,   // depth layers of either version: depth order is possible
    layers,  // version 2's
    rings,
    views,
  };
}

// The files of one time step (its slot in manifest.timesteps), ring by ring:
// the maps' groups, version 1's depth PNGs (one per curve), version 2's layer
// strips (per kind, one per group).
export function filesOfSlot(manifest, slot) {
  return manifest.rings.map((ring) => ({
    ring,
    groups: ring.files[slot].curveGroups,
    depth: manifest.depth && !manifest.layers ? ring.files[slot].depth : [],
    layers: manifest.layers ? LAYER_KINDS.map((k) => ring.files[slot].layers[k]) : [],
  }));
}
