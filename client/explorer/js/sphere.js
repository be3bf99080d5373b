// The sphere of sampled views: which view (or which few views, blended)
// stands for a camera at (azimuth, zenith), and how a drag moves the camera.
// Rings and their azimuths come from the manifest as they are, so pole-aware
// layouts (fewer views on rings near a pole) need no special case.

// Degrees of camera turn per CSS pixel of drag: a drag across the view's
// height turns the camera by half a turn.
export function degreesPerPixel(viewHeightPixels) {
  return 180 / Math.max(1, viewHeightPixels);
}

// Into [0, 360), as the farm's wrapAzimuth (farm/render/camera.cpp).
export function wrap360(degrees) {
  let a = degrees % 360;
  if (a < 0) a += 360;
  return a >= 360 ? 0 : a;  // -1e-17 + 360 rounds to 360
}

// The shorter way round from a to b, in [0, 180].
export function angularDistance(a, b) {
  const d = Math.abs(wrap360(a) - wrap360(b));
  return Math.min(d, 360 - d);
}

export function clampZenith(z) {
  return Math.min(180, Math.max(0, z));
}

// The camera after a drag of (dx, dy) CSS pixels from `start`: the volume
// follows the pointer. Dragging right moves the camera to its left (azimuth
// decreases, as the image's right is the direction of increasing azimuth);
// dragging down moves it towards +z (zenith decreases).
export function dragCamera(start, dx, dy, viewHeightPixels) {
  const k = degreesPerPixel(viewHeightPixels);
  return { azimuth: wrap360(start.azimuth - dx * k), zenith: clampZenith(start.zenith - dy * k) };
}

// Index (into `rings`) of the ring nearest in zenith.
export function nearestRing(rings, zenith) {
  let best = 0;
  for (let i = 1; i < rings.length; ++i)
    if (Math.abs(rings[i].zenith - zenith) < Math.abs(rings[best].zenith - zenith)) best = i;
  return best;
}

// Index of the view of `ring` nearest in azimuth, the shorter way round (so
// 359° picks the view at 0° when that one is nearer: wrap-around is seamless).
export function nearestViewInRing(ring, azimuth) {
  let best = 0;
  for (let k = 1; k < ring.azimuths.length; ++k)
    if (angularDistance(ring.azimuths[k], azimuth) < angularDistance(ring.azimuths[best], azimuth)) best = k;
  return best;
}

export function nearestView(rings, azimuth, zenith) {
  const ring = nearestRing(rings, zenith);
  return { ring, view: nearestViewInRing(rings[ring], azimuth) };
}

// The two views of a ring around `azimuth` and the weight of the second,
// across the seam at 360° as anywhere else.
function azimuthNeighbours(ring, azimuth) {
  const n = ring.azimuths.length;
  if (n === 1) return [{ view: 0, weight: 1 }];
  const a = wrap360(azimuth);
  // The last view at or before a, going round (a below the first view wraps to the last).
  let k0 = n - 1;
  for (let k = 0; k < n; ++k) if (ring.azimuths[k] <= a) k0 = k;
  const k1 = (k0 + 1) % n;
  const gap = wrap360(ring.azimuths[k1] - ring.azimuths[k0]) || 360;
  const t = wrap360(a - ring.azimuths[k0]) / gap;
  return [{ view: k0, weight: 1 - t }, { view: k1, weight: t }];
}

// Up to four views with weights that add up to 1: bilinear in zenith between
// the two rings around it (the nearest ring alone beyond the first or last)
// and in azimuth within each ring.
export function blendedViews(rings, azimuth, zenith) {
  const order = rings.map((r, i) => i).sort((a, b) => rings[a].zenith - rings[b].zenith);
  let lo = order[0], hi = order[0], t = 0;
  if (zenith >= rings[order[order.length - 1]].zenith) {
    lo = hi = order[order.length - 1];
  } else if (zenith > rings[order[0]].zenith) {
    for (let i = 0; i + 1 < order.length; ++i) {
      const a = rings[order[i]], b = rings[order[i + 1]];
      if (zenith >= a.zenith && zenith <= b.zenith) {
        lo = order[i];
        hi = order[i + 1];
        t = (zenith - a.zenith) / (b.zenith - a.zenith);
        break;
      }
    }
  }
  const out = [];
  const add = (ring, w) => {
    if (w <= 0) return;
    for (const n of azimuthNeighbours(rings[ring], azimuth))
      if (n.weight * w > 0) out.push({ ring, view: n.view, weight: n.weight * w });
  };
  if (lo === hi) add(lo, 1);
  else {
    add(lo, 1 - t);
    add(hi, t);
  }
  return out;
}
