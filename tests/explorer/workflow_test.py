"""From keyframes to a video: keyframes survive a reload and a restart of
farm-client view (per set); the path preview plays the frames the farm
renders (compared frame by frame with the farm's own interpolation,
explorer_frame_path) with the subtitles of the rendered video; an annotation
too short to read is warned about; export says what it wrote, and its command
renders it. Run by CTest (tests/explorer/CMakeLists.txt)."""

import glob
import json
import os
import re
import shutil
import subprocess
import sys
import unittest

from selenium.webdriver.common.by import By

sys.path.insert(0, os.path.dirname(__file__))
from explorer_harness import ENV, PageTest, ViewServer, program, read_text, run, wait_for  # noqa: E402


def srt_cues(video):
    """The subtitle track of a video, read back with ffmpeg: [(start, end, text)] in seconds."""
    out = subprocess.run(['ffmpeg', '-loglevel', 'error', '-i', video, '-map', '0:s:0', '-f', 'srt', '-'],
                         stdout=subprocess.PIPE, check=True, timeout=60, text=True).stdout
    t = lambda s: (lambda h, m, rest: int(h) * 3600 + int(m) * 60 + float(rest.replace(',', '.')))(*s.split(':'))
    return [(t(a), t(b), text.strip()) for a, b, text in
            re.findall(r'(\d+:\d+:\d+,\d+) --> (\d+:\d+:\d+,\d+)\n(.*?)(?:\n\n|\Z)', out, re.S)]


def angle_difference(a, b):
    d = abs(a - b) % 360
    return min(d, 360 - d)


class Workflow(PageTest):
    def setUp(self):
        self.open_page()

    def set_input(self, element_id, value):
        self.js("const e = document.getElementById(arguments[0]); e.value = arguments[1]; e.dispatchEvent(new Event('input'))",
                element_id, str(value))

    def items(self):
        return self.driver.find_elements(By.CSS_SELECTOR, '#keyframes li.keyframe')

    def add_keyframe(self, azimuth, zenith, slot, hold=None, easing=None, annotation=None, zoom=1):
        self.js('Object.assign(window.explorer.camera, {azimuth: arguments[0], zenith: arguments[1]}); '
                'window.explorer.setZoom(arguments[3]); window.explorer.setSlot(arguments[2])', azimuth, zenith, slot, zoom)
        wait_for(lambda: self.js('return window.explorer.renderer.has(arguments[0])', slot), 60, f'time step {slot}')
        self.redraw()
        n = len(self.items())
        self.driver.find_element(By.ID, 'add-keyframe').click()
        wait_for(lambda: len(self.items()) == n + 1, 10, 'the new keyframe')
        item = self.items()[n]
        if hold is not None:
            self.js("const e = arguments[0].querySelector('.hold'); e.value = arguments[1]; e.dispatchEvent(new Event('input'))", item, str(hold))
        if easing:
            item.find_element(By.CSS_SELECTOR, f'select.easing option[value="{easing}"]').click()
        if annotation:
            item.find_element(By.CLASS_NAME, 'annotation').send_keys(annotation)

    def small_video(self, name, fps, duration):
        for k, v in [('video-name', name), ('video-width', 64), ('video-height', 48), ('video-fps', fps), ('video-duration', duration),
                     ('video-bitrate', '400k')]:
            self.set_input(k, v)

    def saved(self):
        wait_for(lambda: self.js('return window.explorer.store.pending === null'), 10, 'the work to be saved')
        return self.js('return window.explorer.keyframes.keyframes.map((k) => [k.azimuth, k.zenith, k.time, k.hold, k.annotation, k.thumbnail])')

    def test_keyframes_survive_a_reload_and_a_restart(self):
        self.add_keyframe(30, 60, 0, hold=1.5, annotation='Anfang')
        self.add_keyframe(200, 120, 2, easing='spline')
        self.set_input('video-name', 'kept')
        made = self.saved()
        self.assertEqual(len(made), 2)
        self.assertTrue(made[0][5].startswith('data:image/jpeg'))
        self.open_page(fresh=False)  # a reload
        self.assertEqual(self.saved(), made)
        self.assertEqual(self.js("return document.getElementById('video-name').value"), 'kept')
        self.assertEqual(self.js('return window.explorer.keyframes.keyframes[1].interpolation'), 'spline')
        self.assertEqual(self.items()[0].find_element(By.CLASS_NAME, 'annotation').get_attribute('value'), 'Anfang')
        # farm-client view started again on the set: the same address, the same keyframes.
        url = self.server.url
        self.server.stop()
        self.server = type(self).server = ViewServer(self.set_dir, log=os.path.join(self.dir, 'view-again.log'))
        self.assertEqual(self.server.url, url)
        self.open_page(fresh=False)
        self.assertEqual(self.saved(), made)
        # Another set in the same origin has its own (none).
        other = os.path.join(self.set_dir, 'other')
        shutil.copytree(os.path.join(os.environ['VOLFARM_SOURCE_DIR'], 'tests/data/samples/set-before-one-manifest'), other)
        self.open_page(self.server.url + '?set=set/other/', fresh=False)
        self.assertEqual(self.js('return window.explorer.manifest.job'), 'before-one-manifest')
        self.assertEqual(self.saved(), [])
        self.open_page(fresh=False)
        self.assertEqual(len(self.saved()), 2)
        # A full local storage: the page says the keyframes are not kept, until there is room again.
        self.js("""let i = 0;
                   for (const size of [1 << 20, 1 << 16, 1 << 10, 16, 1])
                     try { for (;; ++i) localStorage.setItem('junk' + i, 'x'.repeat(size)); } catch (e) { ++i; }""")
        self.add_keyframe(90, 90, 1)
        wait_for(lambda: 'could not be kept in the browser' in self.js('return window.explorer.problems.all().storage || ""'), 10,
                 'the storage problem')
        self.js("Object.keys(localStorage).filter((k) => k.startsWith('junk')).forEach((k) => localStorage.removeItem(k))")
        self.set_input('video-name', 'kept again')
        wait_for(lambda: 'storage' not in self.js('return window.explorer.problems.all()'), 10, 'the storage problem to go')

    def test_preview_plays_the_farms_path_with_its_annotations(self):
        # A spline over the north pole after a hold, then a smooth turn down to the last view, held.
        self.add_keyframe(10, 60, 0, hold=0.5, easing='spline', annotation='ascending')
        self.add_keyframe(200, 25, 1, easing='smooth', zoom=1.5)
        self.add_keyframe(90, 150, 2, hold=1, easing='linear', annotation='down below')
        self.small_video('preview', 8, 4)
        job = os.path.join(self.dir, 'preview.xml')
        with open(job, 'w') as f:
            f.write(self.js('return window.explorer.jobXml()'))
        farm = json.loads(run([program('tests/explorer/explorer_frame_path'), job]))
        video = os.path.join(self.dir, 'preview.mkv')
        run([program('worker/farm-render'), job, '-o', video, '--threads', '2'], timeout=300)
        cues = srt_cues(video)
        self.assertEqual([c[2] for c in cues], ['ascending', 'down below'])
        rings = self.js('return window.explorer.manifest.rings.map((r) => [r.zenith, r.azimuths])')
        steps = self.js('return window.explorer.manifest.timesteps')
        camera = self.js('return {...window.explorer.camera}')

        self.driver.find_element(By.ID, 'preview-path').click()
        wait_for(lambda: self.js('return window.explorer.preview.index') >= 3, 20, 'the preview to play by itself')
        self.assertEqual(len(farm['frames']), 32)
        self.assertEqual(self.js('return window.explorer.preview.frames.length'), 32)
        worst = 0
        self.js('window.explorer.preview.pause()')
        for i, f in enumerate(farm['frames']):
            # The frame drawn, then what it shows: its view, the sampled view, the subtitle.
            shown, current, subtitle = self.driver.execute_async_script("""
              const [i, done] = arguments, e = window.explorer, n = e.frames;
              e.preview.seek(i);
              const wait = () => e.frames > n ? done([e.shownView(), e.current(),
                  document.getElementById('subtitle').hidden ? '' : document.getElementById('subtitle').textContent])
                : requestAnimationFrame(wait);
              wait();""", i)
            where = f'frame {i}: page {shown}, farm {f}'
            if 0.01 < f['zenith'] < 179.99:  # on the axis the azimuth is the previous frame's
                worst = max(worst, angle_difference(shown['azimuth'], f['azimuth']))
            worst = max(worst, abs(shown['zenith'] - f['zenith']), angle_difference(shown['roll'], f['roll']))
            self.assertAlmostEqual(shown['zoom'], f['zoom'], delta=1e-4, msg=where)
            # The time step the farm renders (nearest, half up), and the sampled view nearest the frame's camera.
            self.assertEqual(steps[shown['slot']], int(f['time'] + 0.5), where)
            ring = min(range(len(rings)), key=lambda r: abs(rings[r][0] - f['zenith']))
            view = min(range(len(rings[ring][1])), key=lambda v: angle_difference(rings[ring][1][v], f['azimuth']))
            self.assertEqual(current, {'ring': ring, 'view': view}, where)
            for a, b in zip(shown['ranges'], f['ranges']):
                self.assertAlmostEqual(a['alpha'], b['alpha'], delta=1e-4, msg=where)
                self.assertLessEqual(max(abs(int(a['color'][k:k + 2], 16) - int(b['color'][k:k + 2], 16)) for k in (1, 3, 5)), 1, where)
            # The subtitle the video shows at this frame's time.
            t = i / 8
            expected = next((c[2] for c in cues if c[0] - 1e-3 <= t < c[1] - 1e-3), '')
            self.assertEqual(subtitle, expected, f'frame {i} at {t} s')
        print(f'path preview against the farm: {len(farm["frames"])} frames, largest angle difference {worst:.2e} degrees')
        self.assertLess(worst, 1e-3)
        # Stopping gives the user's own view back.
        self.driver.find_element(By.ID, 'preview-path').click()
        self.assertFalse(self.js('return window.explorer.preview.active'))
        self.assertEqual(self.js('return {...window.explorer.camera}'), camera)
        self.assertFalse(self.driver.find_element(By.ID, 'subtitle').is_displayed())

    def test_an_annotation_too_short_to_read_is_warned(self):
        # At 25 fps the last keyframe with hold 0 gets one frame.
        self.small_video('short', 25, 2)
        self.add_keyframe(0, 90, 0)
        self.add_keyframe(90, 90, 1, annotation='the end')
        warning = lambda i: self.items()[i].find_element(By.CLASS_NAME, 'warning')
        self.assertTrue(warning(1).is_displayed())
        self.assertIn('only 0.04 s (1.96 to 2 s), too short to read: give this keyframe a hold', warning(1).text)
        self.assertFalse(warning(0).is_displayed())
        # As the farm's video shows it.
        job = os.path.join(self.dir, 'short.xml')
        with open(job, 'w') as f:
            f.write(self.js('return window.explorer.jobXml()'))
        video = os.path.join(self.dir, 'short.mkv')
        run([program('worker/farm-render'), job, '-o', video, '--threads', '2'], timeout=300)
        (start, end, text), = srt_cues(video)
        self.assertEqual(text, 'the end')
        self.assertAlmostEqual(end - start, 0.04, delta=0.002)
        # A hold of a second: no warning.
        hold = self.items()[1].find_element(By.CLASS_NAME, 'hold')
        hold.clear()
        hold.send_keys('1')
        self.assertFalse(warning(1).is_displayed())
        # A first keyframe that leaves at once for the next: warned too.
        self.items()[0].find_element(By.CLASS_NAME, 'annotation').send_keys('the start')
        transition = self.items()[0].find_element(By.CLASS_NAME, 'transition')
        transition.send_keys('0.5')
        self.assertIn('only 0.5 s (0 to 0.5 s), too short to read: give this keyframe a hold or a transition', warning(0).text)

    def test_export_says_what_it_wrote_and_its_command_renders_it(self):
        self.add_keyframe(0, 90, 0)
        self.add_keyframe(120, 60, 2, annotation='later')
        self.small_video('exported tour', 4, 2)
        self.driver.find_element(By.ID, 'export-job').click()
        path = os.path.join(self.downloads, 'exported_tour.xml')
        wait_for(lambda: os.path.exists(path) and not glob.glob(path + '.crdownload'), 20, 'the downloaded XML')
        note = self.driver.find_element(By.ID, 'export-note')
        self.assertTrue(note.is_displayed())
        text = self.driver.find_element(By.ID, 'export-text').text
        self.assertIn("Saved exported_tour.xml to the browser's downloads: 2 keyframes, 2 s at 4 fps (8 frames of 64×48)", text)
        commands = self.driver.find_element(By.ID, 'export-commands').text.split('\n')
        self.assertEqual(commands, ['farm-client submit exported_tour.xml --watch --fetch exported_tour.mkv',
                                    'farm-render exported_tour.xml -o exported_tour.mkv'])
        # The second command, as it stands, in the downloads folder.
        env = dict(ENV, PATH=os.path.dirname(program('worker/farm-render')) + os.pathsep + ENV['PATH'])
        subprocess.run(['sh', '-c', commands[1]], cwd=self.downloads, env=env, check=True, timeout=300,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        probe = json.loads(subprocess.run(['ffprobe', '-v', 'error', '-show_streams', '-of', 'json',
                                           os.path.join(self.downloads, 'exported_tour.mkv')],
                                          stdout=subprocess.PIPE, check=True, timeout=60).stdout)
        v = [s for s in probe['streams'] if s['codec_type'] == 'video'][0]
        self.assertEqual((v['width'], v['height'], v.get('nb_frames', '8')), (64, 48, '8'))
        # Changing the job hides what no longer holds.
        self.set_input('video-width', 641)
        self.driver.find_element(By.ID, 'export-job').click()
        self.assertFalse(note.is_displayed())


class Problems(PageTest):
    """Errors stand next to what caused them and go once it is fixed."""

    def setUp(self):
        self.open_page()

    def problem(self, key):
        e = self.driver.find_element(By.CSS_SELECTOR, f'[data-problem="{key}"]')
        return e.text if e.is_displayed() else ''

    def inside(self, key, container):
        return self.js(f"""const p = document.querySelector('[data-problem="{key}"]'), c = document.getElementById(arguments[0]);
                          return c.contains(p);""", container)

    def test_video_and_job_problems_beside_their_controls(self):
        self.assertEqual(self.js('return window.explorer.problems.all()'), {}, 'a problem on load')
        self.driver.find_element(By.ID, 'export-job').click()
        self.assertIn('at least one keyframe', self.problem('keyframes'))
        self.assertTrue(self.inside('keyframes', 'keyframe-panel'))
        self.assertIn('the job is not ready: add at least one keyframe', self.problem('job'))
        self.assertTrue(self.inside('job', 'job-panel'))
        self.driver.find_element(By.ID, 'add-keyframe').click()
        wait_for(lambda: self.js('return window.explorer.keyframes.keyframes.length') == 1, 10, 'a keyframe')
        self.assertEqual(self.js('return window.explorer.problems.all()'), {}, 'stays after the keyframe was added')
        # A field's problem: beside it, marked, and gone once fixed.
        for field, key, bad, good, says in [('video-width', 'video-size', 641, 640, 'the width must be even'),
                                            ('video-fps', 'video-fps', 0, 25, 'fps must be more than 0'),
                                            ('video-bitrate', 'video-bitrate', 'lots', '4M', 'the bit rate must be like 4M')]:
            with self.subTest(field=field):
                self.js("const e = document.getElementById(arguments[0]); e.value = arguments[1]; e.dispatchEvent(new Event('input'))", field, str(bad))
                self.assertIn(says, self.problem(key))
                self.assertTrue(self.inside(key, 'video-settings'))
                self.assertEqual(self.driver.find_element(By.ID, field).get_attribute('aria-invalid'), 'true')
                self.driver.find_element(By.ID, 'submit-job').click()
                self.assertIn(says, self.problem('job'))
                self.js("const e = document.getElementById(arguments[0]); e.value = arguments[1]; e.dispatchEvent(new Event('input'))", field, str(good))
                self.assertEqual(self.problem(key), '')
                self.assertEqual(self.problem('job'), '')
                self.assertIsNone(self.driver.find_element(By.ID, field).get_attribute('aria-invalid'))
        # An import that fails says so beside the import button; the next good one clears it.
        bad = os.path.join(self.dir, 'bad.xml')
        with open(bad, 'w') as f:
            f.write('<job kind="video"><dataset source="gen:taylor-green"/><transfer curves="3"/></job>')
        self.driver.find_element(By.ID, 'import-job').send_keys(bad)
        wait_for(lambda: self.problem('import'), 10, 'the import problem')
        self.assertIn('bad.xml was not imported: the job has 3 curves, this sample set 4', self.problem('import'))
        self.assertTrue(self.inside('import', 'job-panel'))
        good = os.path.join(self.dir, 'good.xml')
        with open(good, 'w') as f:
            f.write(self.js('return window.explorer.jobXml()'))
        self.driver.find_element(By.ID, 'import-job').send_keys(good)
        wait_for(lambda: not self.problem('import'), 20, 'the import problem to go')

    def test_a_time_step_that_fails_to_load_says_so_by_the_slider(self):
        broken = os.path.join(self.dir, 'broken')
        shutil.copytree(self.set_dir, broken)
        hidden = os.path.join(self.dir, 'hidden')
        os.makedirs(hidden)
        for f in glob.glob(os.path.join(broken, 't0002_*')):
            shutil.move(f, hidden)
        server = ViewServer(broken, log=os.path.join(self.dir, 'broken-view.log'))
        try:
            self.open_page(server.url)
            wait_for(lambda: self.problem('time'), 30, 'the time step problem')
            self.assertRegex(self.problem('time'), r'time step 2 did not load: t0002_\S+: HTTP 404')
            # Beside the slider: under the time controls, above the view controls.
            below, above, problem = [self.js(f"return document.{q}.getBoundingClientRect().toJSON()") for q in
                                     ["getElementById('time-controls')", "getElementById('view-controls')",
                                      "querySelector('[data-problem=\"time\"]')"]]
            self.assertGreaterEqual(problem['top'], below['bottom'] - 1)
            self.assertLessEqual(problem['bottom'], above['top'] + 1)
            self.assertEqual(self.js("return document.querySelectorAll('#time-cells span')[2].dataset.state"), 'failed')
            # The files back, the step chosen again: it loads, and the problem goes.
            for f in glob.glob(os.path.join(hidden, '*')):
                shutil.move(f, broken)
            self.js('window.explorer.setSlot(2)')
            wait_for(lambda: self.js('return window.explorer.loader.ready(2)'), 30, 'step 2 on the retry')
            self.assertEqual(self.problem('time'), '')
        finally:
            server.stop()


if __name__ == '__main__':
    unittest.main(verbosity=2)
