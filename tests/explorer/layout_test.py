"""The page in the window: at 1024x700, 1280x720 and 1920x1080 nothing
scrolls on load, the image, the time slider and the transfer-function
controls are on screen with every other control (or inside a panel that
scrolls, itself on screen), the image grows with the window, the slider's
thumb stands over its step's cell of the loaded-steps bar, and the page's
icon is served (no 404 in the console). Screenshots of each size are written
to the build folder (explorer-WxH.png). Run by CTest (tests/explorer/CMakeLists.txt)."""

import os
import sys
import unittest
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
from explorer_harness import BUILD, PageTest, png_rgb, wait_for  # noqa: E402

SIZES = [(1024, 700), (1280, 720), (1920, 1080)]

# Every control's box, the viewport, and the nearest ancestor that scrolls
# (its box), for the checks below.
CONTROLS = """
const vw = document.documentElement.clientWidth, vh = document.documentElement.clientHeight;
const box = (e) => { const r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
const scroller = (e) => {
  for (let p = e.parentElement; p && p !== document.body; p = p.parentElement) {
    const s = getComputedStyle(p);
    if (/(auto|scroll)/.test(s.overflowY) && p.scrollHeight > p.clientHeight) return p;
  }
  return null;
};
const shown = (e) => e.checkVisibility({visibilityProperty: true, opacityProperty: false});  // not in a closed <details>
const out = [];
for (const e of document.querySelectorAll('button, input, select, canvas, summary, label.button')) {
  if (!shown(e) && !(e.type === 'file')) continue;
  const target = e.type === 'file' ? e.closest('label') : e;
  if (!shown(target)) continue;
  const s = scroller(target);
  out.push({id: e.id || e.className || e.tagName, box: box(target), scroller: s ? (s.id || s.className) : null,
            scrollerBox: s ? box(s) : null});
}
return {vw, vh, scrollX: window.scrollX, scrollY: window.scrollY, scrollHeight: document.documentElement.scrollHeight,
        scrollWidth: document.documentElement.scrollWidth, controls: out};
"""

# Must be on screen as they are, without scrolling anything (the curves' inputs by class).
ALWAYS = ['view', 'time', 'play', 'add-keyframe', 'export-job', 'submit-job', 'curve-color', 'curve-alpha', 'render-view']


def inside(b, w, h, slack=0.5):
    return b[0] >= -slack and b[1] >= -slack and b[2] <= w + slack and b[3] <= h + slack


class Layout(PageTest):
    def add_keyframes(self, count):
        for i in range(count):
            self.js('window.explorer.camera.azimuth = arguments[0]; window.explorer.draw()', 40 * i)
            self.redraw()
            n = self.js('return window.explorer.keyframes.keyframes.length')
            self.js("document.getElementById('add-keyframe').click()")
            wait_for(lambda: self.js('return window.explorer.keyframes.keyframes.length') == n + 1, 10, 'a keyframe')
        self.js("const a = [...document.querySelectorAll('#keyframes .annotation')].pop(); a.value = 'the last view'; "
                "a.dispatchEvent(new Event('input'))")

    def check_controls(self, where):
        c = self.js(CONTROLS)
        vw, vh = c['vw'], c['vh']
        where += ' (video settings ' + ('open' if self.js("return document.getElementById('video-settings').open") else 'closed') + ')'
        self.assertEqual((c['scrollX'], c['scrollY']), (0, 0), f'{where}: the page scrolled')
        self.assertLessEqual(c['scrollHeight'], vh, f'{where}: the page is taller than the window')
        self.assertLessEqual(c['scrollWidth'], vw, f'{where}: the page is wider than the window')
        seen = set()
        for k in c['controls']:
            seen.add(k['id'])
            if k['id'] in ALWAYS:
                self.assertTrue(inside(k['box'], vw, vh), f"{where}: {k['id']} at {k['box']} is off the {vw}x{vh} window")
                if k['scroller']:  # seen without scrolling its panel
                    b, p = k['box'], k['scrollerBox']
                    self.assertTrue(b[1] >= p[1] - 0.5 and b[3] <= p[3] + 0.5,
                                    f"{where}: {k['id']} at {b} is scrolled out of its panel {k['scroller']} at {p}")
            elif k['scroller']:
                # Reached by scrolling its panel: the panel is on screen.
                self.assertTrue(inside(k['scrollerBox'], vw, vh), f"{where}: {k['id']}'s panel {k['scroller']} is off screen")
            else:
                self.assertTrue(inside(k['box'], vw, vh), f"{where}: {k['id']} at {k['box']} is off the {vw}x{vh} window")
        for a in ALWAYS:
            self.assertIn(a, seen, f'{where}: no {a} found')
        return c

    def resize(self, w, h):
        """A window of w x h, and the page laid out for it."""
        before = self.js('return getComputedStyle(document.documentElement).getPropertyValue("--stage")')
        self.set_window(w, h)
        wait_for(lambda: self.js('return document.documentElement.clientWidth') == w, 10, 'the resize')
        self.redraw()
        return before

    def test_every_control_fits_the_window_at_three_sizes(self):
        stages = []
        for w, h in SIZES:
            with self.subTest(size=f'{w}x{h}'):
                self.set_window(w, h)
                self.open_page()
                self.redraw()
                c = self.check_controls(f'{w}x{h} on load')
                stage = self.js("return document.getElementById('stage').getBoundingClientRect().width")
                stages.append(stage)
                print(f'{w}x{h}: viewport {c["vw"]}x{c["vh"]}, image {stage:.0f} px, {len(c["controls"])} controls')
        # The image grows with the window, past the old 640 px cap.
        self.assertLess(stages[0], stages[1])
        self.assertLess(stages[1], stages[2])
        self.assertGreater(stages[2], 640)
        # With keyframes, annotations and the offline notice the page still fits, at each size.
        self.add_keyframes(4)
        self.js("document.getElementById('submit-job').click()")
        wait_for(lambda: self.js("return !document.getElementById('farm-offline').hidden"), 30, 'the offline notice')
        for w, h in SIZES:
            with self.subTest(size=f'{w}x{h}', keyframes=4):
                self.resize(w, h)
                self.check_controls(f'{w}x{h} with 4 keyframes and the offline notice')
                self.driver.save_screenshot(os.path.join(BUILD or self.dir, f'explorer-{w}x{h}.png'))

    def test_the_thumb_stands_over_its_steps_cell(self):
        self.open_page()
        wait_for(lambda: self.js('return window.explorer.loader.readyCount()') == 3, 60, 'all steps')
        for w, h in SIZES:
            self.resize(w, h)
            slider = self.js("return document.getElementById('time').getBoundingClientRect().toJSON()")
            bar = self.js("return document.getElementById('time-cells').getBoundingClientRect().toJSON()")
            self.assertAlmostEqual(slider['left'], bar['left'], delta=0.5)
            self.assertAlmostEqual(slider['right'], bar['right'], delta=0.5)
            track = self.driver.find_element('id', 'time-track')
            origin = self.js("return document.getElementById('time-track').getBoundingClientRect().toJSON()")
            for step in range(3):
                self.js("window.explorer.setSlot(arguments[0])", step)
                self.redraw()
                png = os.path.join(self.dir, 'track.png')
                track.screenshot(png)
                rgb = png_rgb(png)
                width = round(origin['width'])
                self.assertEqual(len(rgb) % (3 * width), 0)
                # The thumb: the accent colour (#4d9fff) in the slider's row.
                accent = lambda i: abs(rgb[i] - 0x4d) < 40 and abs(rgb[i + 1] - 0x9f) < 40 and rgb[i + 2] > 200
                xs = [x for y in range(int(slider['height'])) for x in range(width) if accent(3 * (y * width + x))]
                self.assertTrue(xs, f'{w}x{h}: no thumb seen at step {step}')
                thumb = origin['left'] + (min(xs) + max(xs) + 1) / 2
                cell = self.js("return document.querySelectorAll('#time-cells span')[arguments[0]].getBoundingClientRect().toJSON()", step)
                print(f'{w}x{h} step {step}: thumb centre {thumb:.1f}, cell {cell["left"]:.1f}..{cell["right"]:.1f}')
                self.assertGreater(thumb, cell['left'])
                self.assertLess(thumb, cell['right'])
                if step == 1:  # a middle cell is centred on its thumb
                    self.assertAlmostEqual(thumb, (cell['left'] + cell['right']) / 2, delta=1.5)

    def test_the_icon_is_served(self):
        for path in ['favicon.svg', 'favicon.ico']:
            r = urllib.request.urlopen(self.server.url + path, timeout=10)
            self.assertEqual(r.status, 200)
            self.assertEqual(r.headers['Content-Type'], 'image/svg+xml')
            self.assertIn(b'<svg', r.read())
        self.driver.get_log('browser')  # what earlier tests left
        self.open_page()
        errors = [e for e in self.driver.get_log('browser') if e['level'] == 'SEVERE']
        self.assertEqual(errors, [], 'the console has errors')


if __name__ == '__main__':
    unittest.main(verbosity=2)
