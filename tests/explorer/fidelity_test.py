"""What the page shows against what the farm renders (issue 21, docs/explorer.md
"Fidelity"): sample sets rendered from data not made for the test (the real
scans of Debian's packages: ITK's T1 head and VolPack's brainsmall, imported
with a threshold; Taylor-Green; sharp nested shells), the page's canvas read
back at a sampled view with the set's own colouring and with changed ones
(every opacity x0.3, x3, the most opaque subrange off, that one alone),
against farm-render of the same view, transfer function and size: PSNR and the
99th percentile of the error. Goal: >= 30 dB with the set's colouring, >= 27 dB
with changed ones. Also at x2.5 on screen (the picture there is the 1:1 one
resampled), and keyframes: a keyframe stores the view on screen, and the
exported video's frame at it matches the page's picture.

VOLFARM_FIDELITY_FULL=1 runs the sets at the samples job's defaults (5 rings x
18 views of 256x256) and two views each, and prints the table of
docs/explorer.md (VOLFARM_FIDELITY_TABLE=FILE writes it there too)."""

import glob
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(__file__))
from explorer_harness import (ENV, ViewServer, chromium, png_rgb, program, run,  # noqa: E402
                              wait_for)

FULL = os.environ.get('VOLFARM_FIDELITY_FULL') == '1'
T1 = '/usr/share/doc/insighttoolkit5-examples/examples/Data/KmeansTest_T1UCharRaw.nii.gz'
BRAIN = '/usr/share/doc/libvolpack1-dev/examples/brainsmall.den'

# name, how its data is made (a farm-convert command or a generator), its <dataset>, its subranges and
# their colouring (the keyframe of its samples job, as examples/brain.xml and t1-head.xml colour them).
SETS = [
    {'name': 't1-head', 'convert': [T1, '-o', '{dir}/t1.vdb', '--grid', 't1'],
     'dataset': '<dataset source="vdb" path="{dir}/t1.vdb" grid="t1"/>', 'curves': 6, 'sigma': 0.04,
     'ranges': [(1, '#c89070', 0.015), (2, '#d8a070', 0.05), (3, '#f0d090', 0.5), (4, '#fff4d0', 0.9)]},
    {'name': 'brainsmall-thresholded',
     'convert': [BRAIN, '-o', '{dir}/brain.vdb', '--dims', '128,128,84', '--type', 'uint8', '--header-bytes', '62',
                 '--spacing', '1,1,1.5', '--threshold', '10'],
     'dataset': '<dataset source="vdb" path="{dir}/brain.vdb" grid="density"/>', 'curves': 6, 'sigma': 0.04,
     'ranges': [(1, '#e8c8a8', 0.3), (2, '#e07040', 0.5), (3, '#fff0c0', 0.9)]},
    {'name': 'taylor-green', 'dataset': '<dataset source="gen:taylor-green" resolution="{res}" timesteps="1"/>',
     'curves': 6, 'sigma': 0.04, 'ranges': [(2, '#2a6fdb', 0.08), (4, '#f2c14e', 0.5), (5, '#e4572e', 0.9)]},
    {'name': 'sphere-shells', 'dataset': '<dataset source="gen:sphere-shells" resolution="{res}"/>',
     'curves': 3, 'sigma': 0.04, 'ranges': [(0, '#f2c14e', 0.6), (1, '#e4572e', 0.1), (2, '#76b041', 0.035)]},
]
SIZE = 256 if FULL else 128
RINGS, VIEWS = (5, 18) if FULL else (3, 4)
# (ring, view) of each set's tested views.
TESTED = [(1, 3), (2, 2)] if FULL else [(1, 1)]
GOAL_DEFAULT, GOAL_CHANGED = 30.0, 27.0


def palette(i, n):
    """farm/transfer/transfer_function.cpp's defaultCurveColor, as manifest.js has it."""
    ramp = [[0.267, 0.005, 0.329], [0.230, 0.322, 0.546], [0.128, 0.567, 0.551], [0.369, 0.789, 0.383],
            [0.993, 0.906, 0.144]]
    t = i / (n - 1) * 4 if n > 1 else 2
    k = min(int(t), 3)
    f = t - k
    return '#' + ''.join('%02x' % int(min(1, max(0, ramp[k][c] * (1 - f) + ramp[k + 1][c] * f)) * 255 + 0.5)
                         for c in range(3))


def colourings(s):
    """[(name, [(index, colour, alpha) per curve])]: the set's own, then the changed ones."""
    n = s['curves']
    base = [[i, palette(i, n), 0.0] for i in range(n)]
    for i, c, a in s['ranges']:
        base[i] = [i, c, a]
    top = max(range(n), key=lambda i: base[i][2])
    out = [('default', base),
           ('all x0.3', [[i, c, a * 0.3] for i, c, a in base]),
           ('all x3', [[i, c, min(1.0, a * 3)] for i, c, a in base]),
           (f'{top} off', [[i, c, 0.0 if i == top else a] for i, c, a in base]),
           (f'{top} alone', [[i, c, a if i == top else 0.0] for i, c, a in base])]
    return [(name, [tuple(r) for r in ranges]) for name, ranges in out]


def ranges_xml(ranges):
    return ''.join(f'<range index="{i}" color="{c}" alpha="{a:.6g}"/>' for i, c, a in ranges)


def psnr(a, b):
    """PSNR (dB) and the 99th percentile of |a - b| (8-bit steps) of two RGB byte strings."""
    assert len(a) == len(b), (len(a), len(b))
    d = sorted(abs(x - y) for x, y in zip(a, b))
    mse = sum(v * v for v in d) / len(d)
    return (99.0 if mse == 0 else 10 * math.log10(255 * 255 / mse)), d[len(d) * 99 // 100]


def upscale(rgb, w, h, scale):
    """Bilinear resampling of a w x h RGB picture to (w scale) x (h scale), pixel centres as the GPU's."""
    W, H = round(w * scale), round(h * scale)
    out = bytearray(W * H * 3)
    for Y in range(H):
        y = min(max((Y + 0.5) / scale - 0.5, 0), h - 1)
        y0 = int(y)
        y1, fy = min(y0 + 1, h - 1), y - y0
        for X in range(W):
            x = min(max((X + 0.5) / scale - 0.5, 0), w - 1)
            x0 = int(x)
            x1, fx = min(x0 + 1, w - 1), x - x0
            for c in range(3):
                v = ((rgb[(y0 * w + x0) * 3 + c] * (1 - fx) + rgb[(y0 * w + x1) * 3 + c] * fx) * (1 - fy) +
                     (rgb[(y1 * w + x0) * 3 + c] * (1 - fx) + rgb[(y1 * w + x1) * 3 + c] * fx) * fy)
                out[(Y * W + X) * 3 + c] = int(v + 0.5)
    return bytes(out)


class Fidelity(unittest.TestCase):
    rows = []

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix='volfarm-fidelity-')
        cls.downloads = os.path.join(cls.dir, 'downloads')
        os.makedirs(cls.downloads)
        cls.sets = {}
        cls.servers = []
        for s in SETS:
            if 'convert' in s and not os.path.exists(s['convert'][0]):
                continue  # the Debian example packages are not installed
            d = os.path.join(cls.dir, s['name'])
            os.makedirs(d)
            if 'convert' in s:
                run([program('tools/farm-convert'), *[a.format(dir=d) for a in s['convert']]])
            dataset = s['dataset'].format(dir=d, res=96 if FULL else 64)
            job = os.path.join(d, 'samples.xml')
            with open(job, 'w') as f:
                f.write(f'''<job kind="samples" name="{s['name']}">
  {dataset}
  <transfer curves="{s['curves']}" sigma="{s['sigma']}"/>
  <samples zenith-steps="{RINGS}" azimuth-steps="{VIEWS}" width="{SIZE}" height="{SIZE}"/>
  <keyframe>{ranges_xml(s['ranges'])}</keyframe>
</job>
''')
            run([program('worker/farm-render'), job, '-o', os.path.join(d, 'set'), '--threads', '2'], timeout=900)
            server = ViewServer(os.path.join(d, 'set'), log=os.path.join(d, 'view.log'))
            cls.servers.append(server)
            cls.sets[s['name']] = {**s, 'dir': d, 'datasetXml': dataset, 'url': server.url}
        cls.driver = chromium(cls.downloads)

    @classmethod
    def tearDownClass(cls):
        cls.driver.quit()
        for s in cls.servers:
            s.stop()
        if cls.rows:
            lines = ['| set | view | colouring | PSNR dB | p99 of the error |', '| --- | --- | --- | --- | --- |']
            lines += [f'| {r[0]} | {r[1]} | {r[2]} | {r[3]:.1f} | {r[4]} |' for r in cls.rows]
            table = '\n'.join(lines)
            print('\n' + table)
            if os.environ.get('VOLFARM_FIDELITY_TABLE'):
                with open(os.environ['VOLFARM_FIDELITY_TABLE'], 'w') as f:
                    f.write(table + '\n')
        if not os.environ.get('VOLFARM_KEEP_TEST_FARM'):
            shutil.rmtree(cls.dir, ignore_errors=True)

    def js(self, script, *args):
        return self.driver.execute_script(script, *args)

    def open_set(self, s):
        self.driver.get(s['url'])
        wait_for(lambda: self.js('return !!window.explorer && window.explorer.frames > 0'), 60, 'the page')
        wait_for(lambda: self.js('return window.explorer.renderer.has(0)'), 60, 'the time step on the GPU')

    def stage(self, size):
        """The picture at `size` x `size` CSS pixels (one device pixel each)."""
        self.js("""const s = document.getElementById('stage');
          for (const k of ['width', 'maxWidth', 'minWidth', 'height', 'maxHeight', 'minHeight']) s.style[k] = arguments[0] + 'px';
          const c = document.getElementById('view');
          c.style.width = arguments[0] + 'px'; c.style.height = arguments[0] + 'px';""", size)

    def show(self, azimuth, zenith, ranges, zoom=1):
        self.js("""const e = window.explorer;
          Object.assign(e.camera, {azimuth: arguments[0], zenith: arguments[1], roll: 0});
          e.setZoom(arguments[3]);
          e.transfer.setAll(arguments[2].map(([index, color, alpha]) => ({index, color, alpha})));""",
                azimuth, zenith, [list(r) for r in ranges], zoom)
        n = self.js('window.explorer.draw(); return window.explorer.frames')
        wait_for(lambda: self.js('return window.explorer.frames') > n, 20, 'a frame')

    def canvas(self):
        w, h, rgb = self.js("""const c = document.getElementById('view');
          const t = document.createElement('canvas'); t.width = c.width; t.height = c.height;
          const g = t.getContext('2d'); g.drawImage(c, 0, 0);
          const d = g.getImageData(0, 0, t.width, t.height).data, rgb = [];
          for (let i = 0; i < d.length; i += 4) rgb.push(d[i], d[i + 1], d[i + 2]);
          return [t.width, t.height, rgb];""")
        return w, h, bytes(rgb)

    def farm(self, s, azimuth, zenith, ranges, size, name):
        """farm-render of the view as an image job."""
        d = s['dir']
        job = os.path.join(d, name + '.xml')
        with open(job, 'w') as f:
            f.write(f'''<job kind="image" name="{name}">
  {s['datasetXml']}
  <transfer curves="{s['curves']}" sigma="{s['sigma']}"/>
  <image width="{size}" height="{size}" format="png"/>
  <keyframe azimuth="{azimuth}" zenith="{zenith}">{ranges_xml(ranges)}</keyframe>
</job>
''')
        out = os.path.join(d, name + '.png')
        run([program('worker/farm-render'), job, '-o', out, '--threads', '2'], timeout=600)
        return png_rgb(out)

    def sampled(self, s, ring, view):
        m = self.js('return window.explorer.manifest')
        r = m['rings'][ring]
        return r['azimuths'][view], r['zenith']

    def test_preview_against_the_farm(self):
        if not self.sets:
            self.skipTest('no sample set could be made')
        failures = []
        for name, s in self.sets.items():
            self.open_set(s)
            self.stage(SIZE)
            for ring, view in TESTED:
                az, zen = self.sampled(s, ring, view)
                for cname, ranges in colourings(s):
                    self.show(az, zen, ranges)
                    w, h, page = self.canvas()
                    self.assertEqual((w, h), (SIZE, SIZE))
                    self.assertEqual(self.js('return window.explorer.current()'), {'ring': ring, 'view': view})
                    farm = self.farm(s, az, zen, ranges, SIZE, f'r{ring}v{view}-{cname.replace(" ", "_")}')
                    db, p99 = psnr(page, farm)
                    goal = GOAL_DEFAULT if cname == 'default' else GOAL_CHANGED
                    self.rows.append((name, f'ring {ring} view {view} ({az:g}°, {zen:g}°)', cname, db, p99))
                    print(f'{name} ring {ring} view {view} {cname}: {db:.1f} dB, p99 {p99}', flush=True)
                    if db < goal:
                        failures.append(f'{name} ring {ring} view {view} {cname}: {db:.1f} dB < {goal}')
        self.assertEqual(failures, [])

    def test_the_picture_at_another_scale_is_the_1_to_1_one_resampled(self):
        s = self.sets.get('t1-head') or next(iter(self.sets.values()))
        self.open_set(s)
        az, zen = self.sampled(s, *TESTED[0])
        ranges = colourings(s)[0][1]
        self.stage(SIZE)
        self.show(az, zen, ranges)
        _, _, one = self.canvas()
        big = round(SIZE * 2.5)
        self.stage(big)
        self.show(az, zen, ranges)
        w, h, page = self.canvas()
        self.assertEqual((w, h), (big, big))
        resampled = upscale(one, SIZE, SIZE, 2.5)
        db, p99 = psnr(page, resampled)
        print(f'x2.5 against the 1:1 picture resampled: {db:.1f} dB, p99 {p99}')
        self.assertGreater(db, 40)
        # Against the farm: its render at the view size, resampled the same way; and at the canvas's size.
        farm = self.farm(s, az, zen, ranges, SIZE, 'scale-view')
        db2, p2 = psnr(page, upscale(farm, SIZE, SIZE, 2.5))
        db3, p3 = psnr(page, self.farm(s, az, zen, ranges, big, 'scale-canvas'))
        print(f'x2.5 against farm-render at {SIZE}x{SIZE} resampled: {db2:.1f} dB, p99 {p2}; '
              f'at {big}x{big}: {db3:.1f} dB, p99 {p3}')
        self.rows.append((s['name'], f'x2.5 on screen, against farm-render at {SIZE}² resampled', 'default', db2, p2))
        self.rows.append((s['name'], f'x2.5 on screen, against farm-render at {big}²', 'default', db3, p3))
        self.assertGreater(db2, GOAL_DEFAULT)

    def test_keyframes_store_the_shown_view_and_the_video_shows_it(self):
        s = self.sets.get('brainsmall-thresholded') or next(iter(self.sets.values()))
        self.open_set(s)
        self.stage(SIZE)
        default, faint = colourings(s)[0][1], colourings(s)[1][1]
        a0, z0 = self.sampled(s, 1, 1)
        a1, z1 = self.sampled(s, 0, 0)
        pictures = []
        for (az, zen), ranges in [((a0 + 7, z0 - 9), default), ((a1 + 5, z1 + 4), faint)]:
            self.show(az, zen, ranges)  # the free camera off the sampled views
            self.assertEqual(self.js("return document.getElementById('view-status').dataset.offView"), 'true')
            self.assertIn('a keyframe takes the shown view', self.js("return document.getElementById('view-status').textContent"))
            pictures.append(self.canvas()[2])
            n = self.js('return window.explorer.keyframes.keyframes.length')
            self.driver.find_element('id', 'add-keyframe').click()
            wait_for(lambda: self.js('return window.explorer.keyframes.keyframes.length') == n + 1, 10, 'the keyframe')
        made = self.js('return window.explorer.keyframes.keyframes.map((k) => [k.azimuth, k.zenith])')
        self.assertEqual(made, [[a0, z0], [a1, z1]], 'the keyframes hold the views shown, not the free camera')
        for k, v in [('video-name', 'fidelity'), ('video-width', SIZE), ('video-height', SIZE), ('video-fps', 2),
                     ('video-duration', 2), ('video-bitrate', '8M')]:
            self.js("const e = document.getElementById(arguments[0]); e.value = arguments[1]; e.dispatchEvent(new Event('input'))",
                    k, str(v))
        self.driver.find_element('id', 'export-job').click()
        path = os.path.join(self.downloads, 'fidelity.xml')
        wait_for(lambda: os.path.exists(path) and not glob.glob(path + '.crdownload'), 20, 'the exported job')
        kfs = ET.parse(path).getroot().findall('keyframe')
        self.assertEqual([(float(k.get('azimuth')), float(k.get('zenith'))) for k in kfs], [(a0, z0), (a1, z1)])
        video = os.path.join(s['dir'], 'fidelity.mkv')
        run([program('worker/farm-render'), path, '-o', video, '--threads', '2'], timeout=600)
        frames = os.path.join(s['dir'], 'frame%d.png')
        subprocess.run(['ffmpeg', '-loglevel', 'error', '-y', '-i', video, frames], check=True, timeout=120, env=ENV)
        count = len(glob.glob(os.path.join(s['dir'], 'frame*.png')))
        for picture, frame, goal, what in [(pictures[0], 1, GOAL_DEFAULT, 'first keyframe, the set\'s colouring'),
                                           (pictures[1], count, GOAL_CHANGED, 'last keyframe, every opacity x0.3')]:
            db, p99 = psnr(picture, png_rgb(frames % frame))
            print(f'video frame {frame} of {count} ({what}) against the page: {db:.1f} dB, p99 {p99}')
            self.rows.append((s['name'], f'video frame at the {what.split(",")[0]}', what.split(', ')[1], db, p99))
            self.assertGreaterEqual(db, goal, what)


if __name__ == '__main__':
    unittest.main(verbosity=2)
