"""Exploring a sample set in the page: the sphere of views, the time slider,
and the recolouring against farm-recolor. Run by CTest (tests/explorer/CMakeLists.txt)."""

import os
import subprocess
import sys
import unittest

from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

sys.path.insert(0, os.path.dirname(__file__))
from explorer_harness import PageTest, png_rgb, program, wait_for  # noqa: E402


class Explore(PageTest):
    def setUp(self):
        self.open_page()

    def drag(self, dx, dy):
        canvas = self.driver.find_element(By.ID, 'view')
        chain = ActionChains(self.driver).move_to_element(canvas).click_and_hold()
        steps = 8
        for _ in range(steps):
            chain.move_by_offset(dx // steps, dy // steps)
        chain.release().perform()
        self.redraw()

    def status(self):
        return self.driver.find_element(By.ID, 'view-status').text

    def test_drag_turns_to_the_expected_ring_and_azimuth(self):
        # The page starts on the middle ring (zenith 90, 8 views) at azimuth 0.
        # A drag across the view's height turns half a turn: left by a third
        # of it is about +60 degrees of azimuth, down by a third about -60 of
        # zenith: ring 0 (zenith 30), whose 4 views (pole-aware) are 90 apart,
        # so the nearest is view 1 at azimuth 90.
        h = self.js("return document.getElementById('view').clientHeight")
        self.assertEqual(self.js('return window.explorer.current()'), {'ring': 1, 'view': 0})
        self.assertEqual(self.js('return window.explorer.manifest.rings.map((r) => r.azimuths.length)'), [4, 8, 4])
        third = (h // 3) // 8 * 8
        self.drag(-third, third)
        self.assertEqual(self.js('return window.explorer.current()'), {'ring': 0, 'view': 1}, self.status())
        self.assertIn('ring 0 (zenith 30°), view 1 (azimuth 90°)', self.status())
        # Right by half the height: -90 degrees, across the seam to about 330,
        # nearer the view at 0 than the one at 270.
        self.drag((h // 2) // 8 * 8, 0)
        self.assertEqual(self.js('return window.explorer.current()'), {'ring': 0, 'view': 0}, self.status())
        az = self.js('return window.explorer.camera.azimuth')
        self.assertGreater(az, 315)
        self.assertLess(az, 345)
        # Blending the neighbouring views (across the seam, and the two rings around zenith 31) changes the picture.
        alone = self.canvas_pixels()[2]
        self.driver.find_element(By.ID, 'blend-views').click()
        self.redraw()
        self.assertNotEqual(self.canvas_pixels()[2], alone)
        # The wheel zooms; the status says so.
        canvas = self.driver.find_element(By.ID, 'view')
        self.js("arguments[0].dispatchEvent(new WheelEvent('wheel', {deltaY: -200, bubbles: true, cancelable: true}))", canvas)
        self.redraw()
        self.assertGreater(self.js('return window.explorer.camera.zoom'), 1.2)
        self.assertIn('zoom ×1.3', self.status())
        # A pinch (two touch pointers moving apart to twice their distance) doubles the zoom.
        before = self.js('return window.explorer.camera.zoom')
        self.js("""const c = arguments[0], r = c.getBoundingClientRect(), x = r.left + r.width / 2, y = r.top + r.height / 2;
          const at = (type, id, dx) => c.dispatchEvent(new PointerEvent(type, {pointerId: id, pointerType: 'touch',
            isPrimary: id === 11, clientX: x + dx, clientY: y, bubbles: true, cancelable: true}));
          at('pointerdown', 11, -50); at('pointerdown', 12, 50);
          for (let k = 1; k <= 5; ++k) { at('pointermove', 11, -50 - 10 * k); at('pointermove', 12, 50 + 10 * k); }
          at('pointerup', 11, -100); at('pointerup', 12, 100);""", canvas)
        self.redraw()
        self.assertAlmostEqual(self.js('return window.explorer.camera.zoom') / before, 2.0, delta=0.01)

    def test_time_slider_changes_the_step(self):
        wait_for(lambda: self.js('return window.explorer.loader.readyCount()') == 3, 60, 'all three time steps')
        self.redraw()
        first = self.canvas_pixels()
        slider = self.driver.find_element(By.ID, 'time')
        slider.click()
        self.js("arguments[0].value = '0'; arguments[0].dispatchEvent(new Event('input'))", slider)
        slider.send_keys(Keys.ARROW_RIGHT)
        self.redraw()
        self.assertEqual(self.js('return window.explorer.camera.slot'), 1)
        self.assertIn('time step 1 (2 of 3', self.status())
        self.assertEqual(self.driver.find_element(By.ID, 'time-label').text, 'step 1')
        self.assertNotEqual(self.canvas_pixels()[2], first[2], 'time step 1 looks like time step 0')
        # Play steps on by itself.
        self.driver.find_element(By.ID, 'play').click()
        wait_for(lambda: self.js('return window.explorer.camera.slot') == 2, 10, 'play to reach step 2')
        self.driver.find_element(By.ID, 'play').click()

    def test_recolour_matches_farm_recolor(self):
        # One canvas pixel per view pixel: the stage at the view's 64x64.
        self.js("""const s = document.getElementById('stage'); s.style.width = '64px'; s.style.height = '64px';
                   Object.assign(window.explorer.camera, {azimuth: 90, zenith: 90, zoom: 1, roll: 0});""")
        colours = ['#ff8000', '#20a0ff', '#ffffff', '#40ff40']
        alphas = ['0.25', '1', '0', '0.6']
        self.js("""const boxes = document.querySelectorAll('#curves .curve');
          arguments[0].forEach((c, i) => {
            const color = boxes[i].querySelector('.curve-color'), alpha = boxes[i].querySelector('.curve-alpha');
            color.value = c; color.dispatchEvent(new Event('input'));
            alpha.value = arguments[1][i]; alpha.dispatchEvent(new Event('input'));
          });""", colours, alphas)
        settings = ['--time', '0', '--ring', '1', '--view', '2']
        for i in range(4):
            settings += ['--color', f'{i}={colours[i]}', '--alpha', f'{i}={alphas[i]}']
        for blend, depth_order in [('weighted', False), ('depth', True)]:
            with self.subTest(blend=blend):
                box = self.driver.find_element(By.ID, 'depth-order')
                if box.is_selected() != depth_order:
                    box.click()
                self.redraw()
                self.assertEqual(self.js('return window.explorer.current()'), {'ring': 1, 'view': 2})
                w, h, page = self.canvas_pixels()
                self.assertEqual((w, h), (64, 64))
                out = os.path.join(self.dir, f'recolor-{blend}.png')
                subprocess.run([program('tools/farm-recolor'), self.set_dir, *settings, '--blend', blend, '-o', out],
                               check=True, timeout=60, stdout=subprocess.DEVNULL)
                farm = png_rgb(out)
                self.assertEqual(len(farm), len(page))
                diffs = [abs(a - b) for a, b in zip(page, farm)]
                mean, worst = sum(diffs) / len(diffs), max(diffs)
                lit = sum(1 for i in range(0, len(farm), 3) if farm[i] + farm[i + 1] + farm[i + 2] > 30)
                print(f'{blend}: page vs farm-recolor mean {mean:.3f}, max {worst} (8-bit steps), {lit} lit pixels')
                self.assertGreater(lit, 200, 'the view is nearly black: the comparison would prove nothing')
                # Issue 5's JPEG tolerance: mean < 0.5, max <= 12 steps of 255.
                self.assertLess(mean, 0.5)
                self.assertLessEqual(worst, 12)
        # Every opacity 0: black, never NaN.
        self.js("""document.querySelectorAll('#curves .curve-alpha').forEach((a) => {
                     a.value = '0'; a.dispatchEvent(new Event('input')); });""")
        self.redraw()
        self.assertEqual(set(self.canvas_pixels()[2]), {0})


if __name__ == '__main__':
    unittest.main(verbosity=2)
