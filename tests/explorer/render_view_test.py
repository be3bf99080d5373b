"""Render this view (issue 25, docs/explorer.md "Render this view"): with a
real farm-scheduler on loopback (warm sessions, its default), the page's
button sends the view on screen, as a keyframe stores it, as an image job of
the canvas's size; the job validates against docs/job.xsd; the farm's render,
read back from the page's canvas over the sample image, is bit for bit
farm-render's own render of the same job on the same ranks; it hides when the
view changes and shows again when the view comes back, toggles against the
sample image, and becomes a keyframe's thumbnail when asked. A refused job is
said next to the button; with no farm the button says how to connect.

The set is of a 256^3 Taylor-Green volume, its view 512x512 on screen: the
latency goal's case (<= 1 s from the click to the render on the canvas). The
test asserts what is shown, not how fast; it prints the times of the first
click (the session starts) and the warm ones after it, and
VOLFARM_RENDER_VIEW_ROUNDS=N / VOLFARM_RENDER_VIEW_TABLE=FILE make it the
benchmark bench/bench_render_view.sh runs (docs/benchmarks.md)."""

import json
import os
import re
import statistics
import sys
import unittest
import xml.etree.ElementTree as ET

from selenium.webdriver.common.by import By

sys.path.insert(0, os.path.dirname(__file__))
from explorer_harness import SAMPLES_JOB, SOURCE, PageTest, png_rgb, program, read_text, run, wait_for  # noqa: E402
from farm_test import OnAFarm  # noqa: E402

# 256^3, two time steps, 4 subranges with depth layers; few small views (the views are not what is tested).
BIG_SET = """<job kind="samples" name="render-view-test">
  <dataset source="gen:taylor-green" resolution="256" timesteps="2"/>
  <transfer curves="4" sigma="0.06"/>
  <samples zenith-steps="3" azimuth-steps="4" width="64" height="64" jpeg-quality="90" depth="true"/>
</job>
"""
SIZE = 512
ROUNDS = int(os.environ.get('VOLFARM_RENDER_VIEW_ROUNDS', '3'))  # warm clicks after the first


def canvas_rgb(page, element_id):
    w, h, rgb = page.js("""const c = document.getElementById(arguments[0]);
      const t = document.createElement('canvas'); t.width = c.width; t.height = c.height;
      const g = t.getContext('2d'); g.drawImage(c, 0, 0);
      const d = g.getImageData(0, 0, t.width, t.height).data, rgb = [];
      for (let i = 0; i < d.length; i += 4) rgb.push(d[i], d[i + 1], d[i + 2]);
      return [t.width, t.height, rgb];""", element_id)
    return w, h, bytes(rgb)


def job_of(last):
    """The job XML a click sent: its root and its one keyframe."""
    root = ET.fromstring(last['xml'].split('\n', 1)[1])  # after the XML declaration
    return {'job': root, 'keyframe': root.find('keyframe')}


class RenderViewPage(PageTest):
    def stage(self, size):
        """The image at `size` x `size` CSS pixels (one device pixel each), as the fidelity test sets it."""
        self.js("""const s = document.getElementById('stage');
          for (const k of ['width', 'maxWidth', 'minWidth', 'height', 'maxHeight', 'minHeight']) s.style[k] = arguments[0] + 'px';""", size)
        self.redraw()
        wait_for(lambda: self.js("return document.getElementById('view').width") == size, 10, f'a {size}px canvas')

    def click_render(self, seconds=300):
        """Clicks the button and waits for the render to be shown or to fail; what the click did."""
        self.js('window.explorer.renderView.last = null')
        self.driver.find_element(By.ID, 'render-view').click()
        wait_for(lambda: self.js('const l = window.explorer.renderView.last; return !!l && (l.state === "shown" || l.state === "failed")'),
                 seconds, 'the render of the view' + self.page_message())
        return self.js('return window.explorer.renderView.last')


class RenderView(OnAFarm, RenderViewPage):
    samples_job = BIG_SET
    times = []

    @classmethod
    def tearDownClass(cls):
        super().tearDownClass()
        if cls.times:
            # submit, render (to the scheduler's done), fetch: on the page's server; request: the click to its answer
            # in the page (the three, the XML made, the HTTP request and the PNG's bytes); draw: decoded and drawn.
            # task: the task in the session, its start to its PNG written (task-0.log); cast: rank 0's ray casting in it.
            lines = ['| click | session | time step | submit ms | render ms | (task ms | cast ms) | fetch ms | request ms | draw ms '
                     '| click to shown ms |',
                     '|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|']
            seen = set()
            for i, t in enumerate(cls.times):
                what = 'cold (a session starts)' if t['cold'] else 'warm, step held' if t['step'] in seen else 'warm, step loaded now'
                seen.add(t['step'])
                t['what'] = what
                lines.append(f"| {i + 1} | {what} | {t['step']:g} | {t['submit']:.0f} | {t['render']:.0f} | {t['task']:.0f} | {t['cast']:.0f} | "
                             f"{t['fetch']:.0f} | {t['request']:.0f} | {t['draw']:.0f} | {t['shown']:.0f} |")
            warm = [t for t in cls.times if t['what'] == 'warm, step held']
            if warm:
                lines += ['', f'| the warm clicks with the step held ({len(warm)}), ms | median | min | max |', '|---|---:|---:|---:|']
                for what, f in [('click to the render on the canvas', lambda t: t['shown']),
                                ("the scheduler's render: submit answered to job done", lambda t: t['render']),
                                ('the task in the session (its start to its PNG written)', lambda t: t['task']),
                                ("rank 0's ray casting", lambda t: t['cast']),
                                ('the scheduler around the task (render - task)', lambda t: t['render'] - t['task']),
                                ("submit + fetch on the page's server", lambda t: t['submit'] + t['fetch']),
                                ('the browser: its request, decode and draw', lambda t: t['shown'] - t['submit'] - t['render'] - t['fetch'])]:
                    v = [f(t) for t in warm]
                    lines.append(f'| {what} | {statistics.median(v):.0f} | {min(v):.0f} | {max(v):.0f} |')
                lines += [f'\ncold (a session starts) {t["shown"]:.0f} ms' for t in cls.times if t['cold']]
            table = '\n'.join(lines)
            print('\n' + table)
            if os.environ.get('VOLFARM_RENDER_VIEW_TABLE'):
                with open(os.environ['VOLFARM_RENDER_VIEW_TABLE'], 'a') as f:
                    f.write(table + '\n' + json.dumps(cls.times) + '\n')

    def show(self, azimuth, zenith, zoom, roll, slot, ranges):
        self.js("""const e = window.explorer;
          Object.assign(e.camera, {azimuth: arguments[0], zenith: arguments[1], roll: arguments[3]});
          document.getElementById('roll').value = String(arguments[3]);
          e.setZoom(arguments[2]); e.setSlot(arguments[4]);
          e.transfer.setAll(arguments[5].map(([index, color, alpha]) => ({index, color, alpha})));""",
                azimuth, zenith, zoom, roll, slot, ranges)
        wait_for(lambda: self.js('return window.explorer.renderer.has(arguments[0])', slot), 60, f'time step slot {slot}')
        self.redraw()

    def record(self, last):
        """A click's times, with the time step it rendered (the first click of a step loads it), whether a session
        started for it (the scheduler's log) and, from the task's log, the task's time in the session (its start
        to its PNG written) and rank 0's ray casting."""
        log = read_text(os.path.join(self.scheduler.dir, 'out', last['jobId'], 'tasks', 'task-0.log'))
        clock = [sum(float(x) * f for x, f in zip(m.groups(), (3600e3, 60e3, 1e3)))
                 for m in re.finditer(r'^\[(?:\d+-\d+-\d+ )?(\d+):(\d+):([\d.]+)\]', log, re.M)]
        cast = re.search(r'^  render +([\d.]+) s', log, re.M)
        started = re.search(rf'session \d+: started for \S*/out/{last["jobId"]}/job\.xml', read_text(self.scheduler.log.name))
        self.times.append({**last['times'], 'step': float(job_of(last)['keyframe'].get('time')), 'cold': bool(started),
                           'task': clock[-1] - clock[0] if len(clock) >= 2 else float('nan'),
                           'cast': float(cast.group(1)) * 1000 if cast else float('nan')})

    def farm_render(self, xml, name):
        """farm-render of the page's job on the ranks the farm renders it with (2: the Scheduler's --ranks)."""
        job = os.path.join(self.dir, name + '.xml')
        with open(job, 'w') as f:
            f.write(xml)
        run(['xmllint', '--noout', '--schema', os.path.join(SOURCE, 'docs/job.xsd'), job])
        out = os.path.join(self.dir, name + '.png')
        run(['mpirun', '-np', '2', '--bind-to', 'none', program('worker/farm-render'), job, '-o', out, '--threads', '1'],
            timeout=600)
        return png_rgb(out)

    def test_render_this_view(self):
        self.open_page()
        wait_for(lambda: self.driver.find_element(By.ID, 'farm-status').get_attribute('data-state') == 'reachable', 30,
                 'the farm badge to say reachable')
        self.stage(SIZE)
        self.assertFalse(self.driver.find_element(By.ID, 'full-render').is_displayed())
        m = self.js('return window.explorer.manifest')
        ring = m['rings'][1]
        az, zen = ring['azimuths'][1], ring['zenith']
        ranges = [[0, '#203080', 0.0], [1, '#2a6fdb', 0.2], [2, '#f2c14e', 0.6], [3, '#e4572e', 0.9]]
        # A free camera off the sampled views: what is shown (and sent) is the sampled view.
        self.show(az + 6, zen - 8, 1.25, 15, 1, ranges)
        last = self.click_render()
        self.assertEqual(last['state'], 'shown', self.page_message())
        self.assertEqual(self.problems(), {})
        self.record(last)

        # The job: an image job of the canvas's size, of the view as a keyframe stores it; valid; farm-render's frame.
        root = job_of(last)['job']
        self.assertEqual(root.get('kind'), 'image')
        self.assertEqual((root.find('image').get('width'), root.find('image').get('height')), (str(SIZE), str(SIZE)))
        k = root.find('keyframe')
        self.assertEqual([float(k.get(a)) for a in ('azimuth', 'zenith', 'zoom', 'roll', 'time')],
                         [az, zen, 1.25, 15, m['timesteps'][1]])
        self.assertEqual([[int(r.get('index')), r.get('color'), float(r.get('alpha'))] for r in k.findall('range')], ranges)
        self.assertEqual(self.js('return window.explorer.keyframeOfView()')['azimuth'], az)
        w, h, shown = canvas_rgb(self, 'full-render')
        self.assertEqual((w, h), (SIZE, SIZE))
        self.assertTrue(self.driver.find_element(By.ID, 'full-render').is_displayed())
        box = lambda i: self.js(f"const r = document.getElementById('{i}').getBoundingClientRect(); return [r.x, r.y, r.width, r.height]")
        self.assertEqual(box('full-render'), box('view'), 'the render lies exactly over the sample image')
        reference = self.farm_render(last['xml'], 'render-view')
        differing = sum(1 for a, b in zip(shown, reference) if a != b)
        print(f'full render on the canvas against farm-render of the same job: {differing} of {len(shown)} bytes differ')
        self.assertEqual(differing, 0)
        _, _, sample = canvas_rgb(self, 'view')
        self.assertNotEqual(sample, shown, 'the sample image under it is another picture')

        # Toggle against the sample image; another view hides it, the same view again shows it.
        self.driver.find_element(By.ID, 'render-compare').click()
        self.assertFalse(self.driver.find_element(By.ID, 'full-render').is_displayed())
        self.driver.find_element(By.ID, 'render-compare').click()
        self.assertTrue(self.driver.find_element(By.ID, 'full-render').is_displayed())
        self.show(az + 90, zen, 1.25, 15, 1, ranges)
        self.assertFalse(self.driver.find_element(By.ID, 'full-render').is_displayed())
        self.assertIn('another view', self.driver.find_element(By.ID, 'render-status').text)
        self.show(az + 6, zen - 8, 1.25, 15, 1, ranges)
        self.assertTrue(self.driver.find_element(By.ID, 'full-render').is_displayed())
        self.assertIn(f'job {last["jobId"]}', self.driver.find_element(By.ID, 'render-status').text)

        # Kept as the thumbnail of this view's keyframe (no new keyframe), then of a new one for a view without.
        self.driver.find_element(By.ID, 'add-keyframe').click()
        wait_for(lambda: self.js('return window.explorer.keyframes.keyframes.length') == 1, 10, 'the keyframe')
        before = self.js('return window.explorer.keyframes.keyframes[0].thumbnail')
        self.driver.find_element(By.ID, 'render-keep').click()
        kept = self.js('return window.explorer.keyframes.keyframes')
        self.assertEqual(len(kept), 1)
        self.assertEqual(kept[0]['thumbnailJob'], last['jobId'])
        self.assertNotEqual(kept[0]['thumbnail'], before)
        self.assertIn('full render', self.driver.find_element(By.CSS_SELECTOR, '#keyframes li.keyframe img').get_attribute('title'))

        # Warm: the session holds the volume; other colours, another view, each a new job.
        for i in range(ROUNDS):
            faint = [[j, c, round(min(1.0, a * (0.3 + 0.2 * i)), 4)] for j, c, a in ranges]
            self.show(m['rings'][i % 3]['azimuths'][0], m['rings'][i % 3]['zenith'], 1, 0, i % 2, faint)
            last = self.click_render()
            self.assertEqual(last['state'], 'shown', self.page_message())
            self.record(last)
            print(f'click {len(self.times)}: {json.dumps(last["times"])}', flush=True)
        self.driver.find_element(By.ID, 'render-keep').click()  # a view without a keyframe: a new one
        self.assertEqual(self.js('return window.explorer.keyframes.keyframes.length'), 2)
        self.assertEqual(self.js('return window.explorer.keyframes.keyframes[1].thumbnailJob'), last['jobId'])
        _, _, shown = canvas_rgb(self, 'full-render')
        self.assertEqual(shown, self.farm_render(last['xml'], 'render-view-warm'), 'the warm render is farm-render\'s too')
        screenshot = os.path.join(os.environ.get('VOLFARM_BINARY_DIR', self.dir), 'explorer-render-view.png')
        self.driver.save_screenshot(screenshot)

    def render_another_dataset(self, path, seconds):
        """Clicks with the set's dataset renamed in the page to the vdb `path`; the problem said above the button."""
        self.open_page()
        wait_for(lambda: self.driver.find_element(By.ID, 'farm-status').get_attribute('data-state') == 'reachable', 30,
                 'the farm badge to say reachable')
        self.js("window.explorer.manifest.dataset = {source: 'vdb', path: arguments[0], grid: 'density'}", path)
        last = self.click_render(seconds)
        self.assertEqual(last['state'], 'failed')
        problem = self.problems().get('render', '')
        print('the page says:', problem)
        self.assertTrue(self.driver.find_element(By.CSS_SELECTOR, '[data-problem="render"]').is_displayed())
        self.assertFalse(self.driver.find_element(By.ID, 'render-offline').is_displayed())
        self.assertFalse(self.driver.find_element(By.ID, 'full-render').is_displayed())
        return problem

    def test_a_refused_view_is_said_next_to_the_button(self):
        # The farm's parser refuses a dataset it does not have.
        self.assertRegex(self.render_another_dataset('no-such-volume.vdb', 60), r'refused.*no-such-volume\.vdb')

    def test_a_failed_job_is_said_next_to_the_button(self):
        # A dataset the farm has but cannot read: accepted, then the task fails; the scheduler's reason for the
        # job is said (the task's own words stay in its log on the farm).
        with open(os.path.join(self.scheduler.dir, 'data', 'broken.vdb'), 'wb') as f:
            f.write(b'not an OpenVDB file' * 64)
        self.assertRegex(self.render_another_dataset('broken.vdb', 300), r'^job \d+ failed: .*refused')


class RenderViewWithoutAFarm(RenderViewPage):
    samples_job = SAMPLES_JOB

    @classmethod
    def client_args(cls):
        return ['--server', 'tcp://127.0.0.1:9', '--insecure', '--timeout', '2']

    def test_no_farm_says_how_to_connect(self):
        self.open_page()
        wait_for(lambda: self.driver.find_element(By.ID, 'farm-status').get_attribute('data-state') == 'unreachable', 30,
                 'the farm badge to say unreachable')
        last = self.click_render(60)
        self.assertEqual(last['state'], 'failed')
        notice = self.driver.find_element(By.ID, 'render-offline')
        self.assertTrue(notice.is_displayed())
        self.assertIn('The farm at tcp://127.0.0.1:9 does not answer', self.driver.find_element(By.ID, 'render-offline-text').text)
        self.assertEqual(self.driver.find_element(By.ID, 'render-offline-commands').text.split('\n')[0], 'farm-client list')
        self.assertFalse(self.driver.find_element(By.ID, 'full-render').is_displayed())
        notice.find_element(By.CSS_SELECTOR, 'button.dismiss').click()
        self.assertFalse(notice.is_displayed())


if __name__ == '__main__':
    unittest.main(verbosity=2)
