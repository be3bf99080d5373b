"""The page speaks the data's language: the variable and its units, the value
range with data values on the transfer function's axis, each subrange's
interval of values and what a subrange is, and the physical time of the steps
(all from the samples job's <dataset units time-per-step>, through the
manifest); the exported video job keeps them. A set written before the
manifest said them still loads and shows what it has. Run by CTest."""

import math
import os
import shutil
import sys
import unittest
import xml.etree.ElementTree as ET

from selenium.webdriver.common.by import By

sys.path.insert(0, os.path.dirname(__file__))
from explorer_harness import SOURCE, PageTest, run, wait_for  # noqa: E402

# The harness's pole-aware set, with units and a physical time per step.
SAMPLES_JOB = """<job kind="samples" name="explorer-context">
  <dataset source="gen:taylor-green" resolution="32" timesteps="3" units="1/s" time-start="0.5" time-per-step="0.25"
           time-units="s"/>
  <transfer curves="4" sigma="0.06"/>
  <samples zenith-steps="3" azimuth-steps="8" width="64" height="64" jpeg-quality="95" depth="true" pole-aware="true"/>
</job>
"""


class Context(PageTest):
    samples_job = SAMPLES_JOB

    def setUp(self):
        self.open_page()

    def text(self, element_id):
        return self.driver.find_element(By.ID, element_id).text

    def test_variable_units_values_and_subranges(self):
        header = self.text('data-context')
        self.assertIn('vorticity magnitude [1/s]', header)
        self.assertIn('values 0 to 2', header)  # taylor-green's range
        self.assertIn('0.25 s per step', header)
        self.assertIn('vorticity magnitude [1/s]', self.text('transfer-variable'))
        # The axis: round data values where the farm's normalised x puts them.
        ticks = self.js('return window.explorer.transfer.drawnTicks')
        self.assertGreaterEqual(len(ticks), 3)
        for t in ticks:
            self.assertAlmostEqual(float(t['text']), 2 * t['x'], places=6)
        self.assertEqual(ticks[0]['text'], '0')
        self.assertEqual(ticks[-1]['text'], '2')
        # Each subrange's interval: where its Gaussian is above half its peak, in data values.
        sigma, n = 0.06, 4
        half = math.sqrt(2 * math.log(2)) * sigma
        boxes = self.driver.find_elements(By.CSS_SELECTOR, '#curves .curve')
        self.assertEqual(len(boxes), n)
        for i, box in enumerate(boxes):
            centre = (i + 1) / (n + 1)
            lo, hi = 2 * (centre - half), 2 * (centre + half)
            self.assertEqual(box.find_element(By.CLASS_NAME, 'interval').text, f'{lo:.2f}–{hi:.2f}')
            self.assertIn(f'subrange {i}: vorticity magnitude [1/s] {lo:.2f}–{hi:.2f}', box.get_attribute('title'))
        # What a subrange is: a legend that opens.
        help_ = self.driver.find_element(By.ID, 'subrange-help')
        self.assertFalse(help_.find_element(By.TAG_NAME, 'p').is_displayed())
        help_.find_element(By.TAG_NAME, 'summary').click()
        explanation = help_.find_element(By.TAG_NAME, 'p')
        self.assertTrue(explanation.is_displayed())
        self.assertIn('Gaussian bumps over the data values', explanation.text)

    def test_physical_time(self):
        # Step k is at 0.5 + 0.25 k seconds: slider label, status, keyframes.
        wait_for(lambda: self.js('return window.explorer.loader.readyCount()') == 3, 60, 'all steps')
        self.js('window.explorer.setSlot(2)')
        self.redraw()
        self.assertEqual(self.text('time-label'), 'step 2 · t = 1 s')
        self.assertIn('time step 2, t = 1 s', self.text('view-status'))
        self.js('window.explorer.setSlot(1)')
        self.redraw()
        self.assertEqual(self.text('time-label'), 'step 1 · t = 0.75 s')
        self.driver.find_element(By.ID, 'add-keyframe').click()
        wait_for(lambda: self.driver.find_elements(By.CSS_SELECTOR, '#keyframes .camera'), 10, 'the keyframe')
        self.assertIn('step 1 · t = 0.75 s', self.driver.find_element(By.CSS_SELECTOR, '#keyframes .camera').text)
        # The video job keeps what the steps and values mean (its time label would show it), and is valid.
        xml = self.js('return window.explorer.jobXml()')
        dataset = ET.fromstring(xml.encode()).find('dataset')
        self.assertEqual((dataset.get('units'), dataset.get('time-start'), dataset.get('time-per-step'), dataset.get('time-units')),
                         ('1/s', '0.5', '0.25', 's'))
        path = os.path.join(self.dir, 'context-video.xml')
        with open(path, 'w') as f:
            f.write(xml)
        run(['xmllint', '--noout', '--schema', os.path.join(SOURCE, 'docs/job.xsd'), path])


class ASetWrittenBefore(PageTest):
    """tests/data/samples/set-before-one-manifest: no variable, units or time in its manifest."""

    @classmethod
    def make_set(cls, folder):
        old = os.path.join(folder, 'old-set')
        shutil.copytree(os.path.join(SOURCE, 'tests/data/samples/set-before-one-manifest'), old)
        return old

    def test_it_loads_and_shows_what_it_has(self):
        self.open_page()
        self.assertEqual(self.js('return window.explorer.manifest.job'), 'before-one-manifest')
        self.assertIn('value', self.driver.find_element(By.ID, 'data-context').text)
        self.assertNotIn('per step', self.driver.find_element(By.ID, 'data-context').text)
        self.assertEqual(self.driver.find_element(By.ID, 'time-label').text, 'step 0')
        ticks = self.js('return window.explorer.transfer.drawnTicks')
        lo, hi = self.js('return window.explorer.manifest.raw.dataset.valueRange')
        self.assertAlmostEqual(float(ticks[0]['text']), lo + ticks[0]['x'] * (hi - lo), places=6)
        self.assertEqual(self.js('return window.explorer.problems.all()'), {})
        w, h, rgb = self.canvas_pixels()
        self.assertGreater(sum(1 for i in range(0, len(rgb), 3) if rgb[i] + rgb[i + 1] + rgb[i + 2] > 30), 100, 'the view is black')
        xml = self.js('return window.explorer.jobXml()')
        self.assertNotIn('units=', xml)
        self.assertNotIn('time-per-step=', xml)


if __name__ == '__main__':
    unittest.main(verbosity=2)
