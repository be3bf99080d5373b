// A decoder for the 16-bit greyscale PNGs of depth layers
// (farm/samples/depth_layers.h). The browser's own image decoding gives 8
// bits per channel, and the depth codes need all 16 (code 0 means "no
// crossing", 1 the nearest depth), so the page reads these files itself:
// chunks, zlib through DecompressionStream, the five scanline filters.

export async function decodePngGray16(buffer, name = 'PNG') {
  const bytes = new Uint8Array(buffer);
  const fail = (what) => {
    throw new Error(`${name}: ${what}`);
  };
  const signature = [137, 80, 78, 71, 13, 10, 26, 10];
  if (bytes.length < 8 || signature.some((b, i) => bytes[i] !== b)) fail('not a PNG file');
  const view = new DataView(buffer instanceof ArrayBuffer ? buffer : bytes.buffer);
  let width = 0, height = 0, pos = 8;
  const idat = [];
  let sawEnd = false;
  while (pos + 8 <= bytes.length) {
    const length = view.getUint32(pos);
    const type = String.fromCharCode(...bytes.subarray(pos + 4, pos + 8));
    const data = bytes.subarray(pos + 8, pos + 8 + length);
    if (data.length !== length) fail(`chunk ${type} is cut short`);
    if (type === 'IHDR') {
      width = view.getUint32(pos + 8);
      height = view.getUint32(pos + 12);
      const bitDepth = data[8], colorType = data[9], interlace = data[12];
      if (bitDepth !== 16 || colorType !== 0) fail(`is not 16-bit greyscale (bit depth ${bitDepth}, colour type ${colorType})`);
      if (interlace !== 0) fail('is interlaced');
    } else if (type === 'IDAT') {
      idat.push(data);
    } else if (type === 'IEND') {
      sawEnd = true;
      break;
    }
    pos += 12 + length;
  }
  if (!width || !height) fail('has no IHDR');
  if (!sawEnd) fail('has no IEND (cut short?)');
  const compressed = new Blob(idat);
  const raw = new Uint8Array(
    await new Response(compressed.stream().pipeThrough(new DecompressionStream('deflate'))).arrayBuffer(),
  );
  const stride = width * 2, bpp = 2;
  if (raw.length < (stride + 1) * height) fail(`holds ${raw.length} bytes of pixels, ${(stride + 1) * height} expected`);
  const out = new Uint16Array(width * height);
  let prev = new Uint8Array(stride), cur = new Uint8Array(stride);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let i = 0; i < stride; ++i) {
      const a = i >= bpp ? cur[i - bpp] : 0, b = prev[i], c = i >= bpp ? prev[i - bpp] : 0;
      let v = line[i];
      switch (filter) {
        case 0: break;
        case 1: v += a; break;
        case 2: v += b; break;
        case 3: v += (a + b) >> 1; break;
        case 4: {
          const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
          v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
          break;
        }
        default: fail(`row ${y} has an unknown filter ${filter}`);
      }
      cur[i] = v & 255;
    }
    for (let x = 0; x < width; ++x) out[y * width + x] = (cur[2 * x] << 8) | cur[2 * x + 1];
    [prev, cur] = [cur, prev];
  }
  return { width, height, data: out };
}
