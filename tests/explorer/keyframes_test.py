"""The keyframe list: three keyframes, one annotated, reordered by dragging,
exported; the XML validates against docs/job.xsd, farm-render renders it
unchanged, and its keyframes are the ones made. Then imported again."""

import glob
import json
import os
import subprocess
import sys
import unittest
import xml.etree.ElementTree as ET

from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By

sys.path.insert(0, os.path.dirname(__file__))
from explorer_harness import SOURCE, PageTest, program, read_text, run, wait_for  # noqa: E402

ANNOTATION = 'Wirbel über der Mitte — 渦'


class Keyframes(PageTest):
    def setUp(self):
        self.open_page()

    def set_input(self, element_id, value):
        self.js("const e = document.getElementById(arguments[0]); e.value = arguments[1]; e.dispatchEvent(new Event('input'))",
                element_id, str(value))

    def add_keyframe(self, azimuth, zenith, slot):
        self.js('Object.assign(window.explorer.camera, {azimuth: arguments[0], zenith: arguments[1]}); window.explorer.setSlot(arguments[2])',
                azimuth, zenith, slot)
        wait_for(lambda: self.js('return window.explorer.renderer.has(arguments[0])', slot), 60, f'time step {slot}')
        self.redraw()
        n = len(self.items())
        self.driver.find_element(By.ID, 'add-keyframe').click()
        wait_for(lambda: len(self.items()) == n + 1, 10, 'the new keyframe')

    def items(self):
        return self.driver.find_elements(By.CSS_SELECTOR, '#keyframes li.keyframe')

    def test_three_keyframes_annotated_reordered_exported_and_rendered(self):
        made = [(0, 90, 0), (90, 30, 1), (270, 150, 2)]
        for az, zen, slot in made:
            self.add_keyframe(az, zen, slot)
        self.assertEqual(self.driver.find_element(By.ID, 'keyframe-count').text, '3 keyframes')
        for li in self.items():  # each has its thumbnail
            self.assertTrue(li.find_element(By.TAG_NAME, 'img').get_attribute('src').startswith('data:image/jpeg'))
        # Annotate the second; give it a hold, a transition and an easing.
        second = self.items()[1]
        second.find_element(By.CLASS_NAME, 'annotation').send_keys(ANNOTATION)
        for cls, value in [('hold', '0.5'), ('transition', '1')]:
            f = second.find_element(By.CLASS_NAME, cls)
            f.clear()
            f.send_keys(value)
        second.find_element(By.CSS_SELECTOR, 'select.easing option[value="spline"]').click()
        # Drag the third by its handle above the first.
        handle = self.items()[2].find_element(By.CLASS_NAME, 'handle')
        top = self.items()[0]
        ActionChains(self.driver).click_and_hold(handle).move_to_element_with_offset(top, 0, -top.size['height'] // 2 + 2) \
            .move_by_offset(0, -1).release().perform()
        order = self.js('return window.explorer.keyframes.keyframes.map((k) => k.azimuth)')
        self.assertEqual(order, [270, 0, 90])
        # Delete and edit: a fourth keyframe, then gone.
        self.add_keyframe(45, 90, 0)
        self.items()[3].find_element(By.CLASS_NAME, 'delete').click()
        self.assertEqual(len(self.items()), 3)
        # Video settings, then export.
        for k, v in [('video-name', 'explorer-tour'), ('video-width', 64), ('video-height', 48), ('video-fps', 4),
                     ('video-duration', 2), ('video-bitrate', '400k')]:
            self.set_input(k, v)
        self.assertEqual(self.problems(), {})
        self.driver.find_element(By.ID, 'export-job').click()
        path = os.path.join(self.downloads, 'explorer-tour.xml')
        wait_for(lambda: os.path.exists(path) and not glob.glob(path + '.crdownload'), 20, 'the downloaded XML')
        text = read_text(path)

        # Valid against the schema, rendered unchanged by farm-render.
        run(['xmllint', '--noout', '--schema', os.path.join(SOURCE, 'docs/job.xsd'), path])
        video = os.path.join(self.dir, 'tour.mkv')
        run([program('worker/farm-render'), path, '-o', video, '--threads', '2'], timeout=600)
        probe = json.loads(subprocess.run(['ffprobe', '-v', 'error', '-show_streams', '-of', 'json', video],
                                          stdout=subprocess.PIPE, check=True, timeout=60).stdout)
        v = [s for s in probe['streams'] if s['codec_type'] == 'video'][0]
        self.assertEqual((v['width'], v['height']), (64, 48))
        self.assertTrue(any(s['codec_type'] == 'subtitle' for s in probe['streams']), 'the annotation is a subtitle')

        # Its keyframes are the ones made, in the new order.
        job = ET.fromstring(text.encode('utf-8'))
        kfs = job.findall('keyframe')
        self.assertEqual([(float(k.get('azimuth')), float(k.get('zenith')), float(k.get('time'))) for k in kfs],
                         [(270, 150, 2), (0, 90, 0), (90, 30, 1)])
        annotated = kfs[2]
        self.assertEqual(annotated.findtext('annotation'), ANNOTATION)
        self.assertEqual((annotated.get('hold'), annotated.get('transition'), annotated.get('interpolation')),
                         ('0.5', '1', 'spline'))
        self.assertEqual([k.findtext('annotation') for k in kfs[:2]], [None, None])
        self.assertEqual(len(kfs[0].findall('range')), 4)
        v = job.find('video')
        self.assertEqual((v.get('width'), v.get('height'), v.get('fps'), v.get('duration'), v.get('bitrate')),
                         ('64', '48', '4', '2', '400k'))

        # Import it into a fresh page: the same keyframes, thumbnails made anew.
        self.open_page()
        self.driver.find_element(By.ID, 'import-job').send_keys(path)
        thumbnails = "return [...document.querySelectorAll('#keyframes li.keyframe img')].map((i) => i.src)"
        wait_for(lambda: (lambda t: len(t) == 3 and all(s.startswith('data:image/jpeg') for s in t))(self.js(thumbnails)),
                 30, 'the imported keyframes with their thumbnails')
        self.assertEqual(self.items()[2].find_element(By.CLASS_NAME, 'annotation').get_attribute('value'), ANNOTATION)
        self.assertEqual(self.js('return window.explorer.jobXml()'), text)


if __name__ == '__main__':
    unittest.main(verbosity=2)
