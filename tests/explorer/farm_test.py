"""The page and the farm: with a real farm-scheduler on loopback, submit from
the page, see the progress, and play the fetched video; without one, the page
says so and offers the job XML to save. Also the page's server: it serves
only its two folders."""

import glob
import os
import shutil
import subprocess
import sys
import time
import unittest
import urllib.error
import urllib.request

from selenium.webdriver.common.by import By

sys.path.insert(0, os.path.dirname(__file__))
from explorer_harness import ENV, PageTest, ViewServer, program, read_text, run, stop_process, wait_for  # noqa: E402


class Scheduler:
    """farm-scheduler on 127.0.0.1 (a port it picks), with fresh keys and one allowed client."""

    def __init__(self, folder):
        self.dir = folder
        keys = os.path.join(folder, 'keys')
        run([program('scheduler/farm-scheduler'), 'keygen', keys])
        run([program('client/farm-client'), 'keygen', os.path.join(folder, 'alice')])
        shutil.copy(os.path.join(folder, 'alice', 'client.pub'), os.path.join(keys, 'clients', 'alice.pub'))
        endpoint_file = os.path.join(folder, 'endpoint')
        os.makedirs(os.path.join(folder, 'data'), exist_ok=True)
        self.log = open(os.path.join(folder, 'scheduler.log'), 'w')
        self.process = subprocess.Popen(
            [program('scheduler/farm-scheduler'), '--listen', 'tcp://127.0.0.1:*', '--endpoint-file', endpoint_file,
             '--db', os.path.join(folder, 'queue.sqlite'), '--data-root', os.path.join(folder, 'data'),
             '--output-root', os.path.join(folder, 'out'), '--keys', keys, '--ranks', '2', '--threads-per-rank', '1',
             '--stop-after', '600'], stdout=self.log, stderr=subprocess.STDOUT, env=ENV)
        wait_for(lambda: os.path.exists(endpoint_file) or self.process.poll() is not None, 30, 'farm-scheduler')
        if self.process.poll() is not None:
            raise AssertionError('farm-scheduler did not start:\n' + read_text(os.path.join(folder, 'scheduler.log')))
        time.sleep(0.2)
        self.endpoint = read_text(endpoint_file).strip()
        self.client_args = ['--server', self.endpoint, '--server-key', os.path.join(keys, 'server.pub'),
                            '--key', os.path.join(folder, 'alice'), '--timeout', '20']

    def stop(self):
        stop_process(self.process, 20)
        self.log.close()


def submit_from_the_page(page, badge):
    """Waits for the farm badge to say `badge`, makes a small two-keyframe video and sends it."""
    page.open_page()
    wait_for(lambda: page.driver.find_element(By.ID, 'farm-status').get_attribute('data-state') == badge, 30,
             f'the farm badge to say {badge}')
    small_video(page)
    page.driver.find_element(By.ID, 'submit-job').click()


def small_video(page):
    for k, v in [('video-name', 'from-the-page'), ('video-width', 64), ('video-height', 48), ('video-fps', 4),
                 ('video-duration', 2)]:
        page.js("const e = document.getElementById(arguments[0]); e.value = arguments[1]; e.dispatchEvent(new Event('input'))",
                k, str(v))
    for az in (0, 120):
        page.js('window.explorer.camera.azimuth = arguments[0]', az)
        page.redraw()
        n = page.js('return window.explorer.keyframes.keyframes.length')
        page.driver.find_element(By.ID, 'add-keyframe').click()
        wait_for(lambda: page.js('return window.explorer.keyframes.keyframes.length') == n + 1, 10, 'a keyframe')


class OnAFarm:
    """A PageTest's page with a Scheduler of its own (before PageTest among the bases)."""

    @classmethod
    def client_args(cls):
        cls.scheduler = Scheduler(os.path.join(cls.dir, 'farm'))
        return cls.scheduler.client_args

    @classmethod
    def tearDownClass(cls):
        super().tearDownClass()
        cls.scheduler.stop()


class WithAFarm(OnAFarm, PageTest):

    def test_submit_watch_and_play_the_video(self):
        submit_from_the_page(self, 'reachable')
        wait_for(lambda: self.driver.find_element(By.ID, 'job-progress').is_displayed(), 30,
                 'the job in the page' + self.page_message())
        job = self.driver.find_element(By.ID, 'job-id').text
        self.assertRegex(job, r'^job \S+$')
        seen = set()

        def progressed():
            seen.add(self.driver.find_element(By.ID, 'job-progress-text').text)
            return self.driver.find_element(By.ID, 'result').is_displayed() or bool(self.page_message()[2:])
        wait_for(progressed, 300, 'the video to come back')
        self.assertEqual(self.page_message(), ': ')
        self.assertEqual(self.problems(), {})
        print('progress texts seen:', sorted(seen))
        self.assertTrue(any(t.endswith('frames') or 'frame' in t for t in seen if t), seen)
        self.assertIn('done', self.driver.find_element(By.ID, 'job-stage').text)
        wait_for(lambda: self.js("return document.getElementById('result-video').readyState") >= 1, 60,
                 'the video element to load the video')
        size = self.js("const v = document.getElementById('result-video'); return [v.videoWidth, v.videoHeight, v.duration]")
        print('the video element reports', size)
        self.assertEqual(size[:2], [64, 48])
        self.assertAlmostEqual(size[2], 2.0, delta=0.3)
        self.check_the_live_preview_is_the_last_frame()
        self.js("document.getElementById('result-video').play()")
        wait_for(lambda: self.js("return document.getElementById('result-video').currentTime") > 0.2, 20, 'playback')
        screenshot = os.path.join(os.environ.get('VOLFARM_BINARY_DIR', self.dir), 'explorer-farm.png')
        self.driver.save_screenshot(screenshot)

    def check_the_live_preview_is_the_last_frame(self):
        # The progress view shows the job's live preview: by the end, its last finished frame, as the video has it.
        wait_for(lambda: self.js("const i = document.getElementById('job-preview'); return !i.hidden && i.complete && i.naturalWidth") == 64,
                 30, 'the live preview in the progress view')
        self.assertEqual(self.js("return document.getElementById('job-preview').naturalHeight"), 48)
        self.assertGreater(int(self.js("return document.getElementById('job-preview').dataset.seq")), 0)

        def difference_at(time):  # mean |preview - video frame at `time`| per channel, 0..255
            self.js("const v = document.getElementById('result-video'); v.pause(); window.seeked = false;"
                    "v.addEventListener('seeked', () => { window.seeked = true; }, { once: true }); v.currentTime = arguments[0]", time)
            wait_for(lambda: self.js('return window.seeked'), 20, f'the video to seek to {time} s')
            return self.js("""
                const pixels = (el) => { const c = document.createElement('canvas'); c.width = 64; c.height = 48;
                  const g = c.getContext('2d'); g.drawImage(el, 0, 0, 64, 48); return g.getImageData(0, 0, 64, 48).data; };
                const a = pixels(document.getElementById('job-preview')), b = pixels(document.getElementById('result-video'));
                let s = 0;
                for (let i = 0; i < a.length; i += 4) s += Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]);
                return s / (a.length / 4 * 3);""")
        duration = self.js("return document.getElementById('result-video').duration")
        last, first = difference_at(duration - 0.05), difference_at(0)
        print(f'live preview against the video: last frame {last:.2f}, first frame {first:.2f} (mean per channel)')
        self.assertLess(last, 6, 'the preview is the last frame, but for H.264 and colour conversion')
        self.assertGreater(first, last + 2, 'and not the first')

    def test_the_exported_command_sends_it(self):
        # farm-client's settings where the export's command finds them, the config file.
        config = os.path.join(self.dir, 'client.toml')
        args = dict(zip(self.scheduler.client_args[::2], self.scheduler.client_args[1::2]))
        with open(config, 'w') as f:
            f.write(f'server = "{args["--server"]}"\nserver-key = "{args["--server-key"]}"\nkey = "{args["--key"]}"\n')
        self.open_page()
        small_video(self)
        self.js("const e = document.getElementById('video-name'); e.value = 'sent-by-command'; e.dispatchEvent(new Event('input'))")
        self.driver.find_element(By.ID, 'export-job').click()
        path = os.path.join(self.downloads, 'sent-by-command.xml')
        wait_for(lambda: os.path.exists(path) and not glob.glob(path + '.crdownload'), 20, 'the downloaded XML')
        command = self.driver.find_element(By.ID, 'export-commands').text.split('\n')[0]
        self.assertEqual(command, 'farm-client submit sent-by-command.xml --watch --fetch sent-by-command.mkv')
        env = dict(ENV, VOLFARM_CLIENT_CONFIG=config, PATH=os.path.dirname(program('client/farm-client')) + os.pathsep + ENV['PATH'])
        subprocess.run(['sh', '-c', command], cwd=self.downloads, env=env, check=True, timeout=300,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.assertTrue(os.path.getsize(os.path.join(self.downloads, 'sent-by-command.mkv')) > 0)

    def test_view_a_job_id_fetches_its_set_first(self):
        job = os.path.join(self.dir, 'set.xml')  # the set's own job, rendered again by the farm
        client = [program('client/farm-client'), *self.scheduler.client_args]
        out = run([*client, 'submit', job, '--watch'], timeout=300)
        job_id = out.strip().split('\n')[0].split()[-1]
        fetched = os.path.join(self.dir, 'fetched-set')
        server = ViewServer(job_id, [*self.scheduler.client_args], log=os.path.join(self.dir, 'view-job.log'),
                            extra=['--fetch-to', fetched])
        try:
            self.assertTrue(os.path.exists(os.path.join(fetched, 'manifest.json')))
            served = urllib.request.urlopen(server.url + 'set/manifest.json', timeout=10).read()
            with open(os.path.join(fetched, 'manifest.json'), 'rb') as f:
                self.assertEqual(served, f.read())
            self.assertIn(b'"format":"volfarm-samples"', served.replace(b' ', b''))
        finally:
            server.stop()


class WithoutAFarm(PageTest):
    @classmethod
    def client_args(cls):
        # Nothing listens there: the page must say so.
        return ['--server', 'tcp://127.0.0.1:9', '--insecure', '--timeout', '2']

    def test_unreachable_farm_offers_the_job_xml(self):
        submit_from_the_page(self, 'unreachable')
        wait_for(lambda: self.driver.find_element(By.ID, 'farm-offline').is_displayed(), 30, 'the offline notice')
        self.assertIn('The farm at tcp://127.0.0.1:9 does not answer. Is it running, and can this computer reach it?',
                      self.driver.find_element(By.ID, 'farm-offline-text').text)
        # How to connect, in a box to copy: ask the farm, or tunnel to it and start the page through the tunnel.
        self.assertEqual(self.driver.find_element(By.ID, 'farm-offline-commands').text.split('\n'),
                         ['farm-client list', 'ssh -N -L 9:127.0.0.1:9 YOU@LOGIN-NODE &',
                          f'farm-client --server tcp://127.0.0.1:9 view {os.path.realpath(self.set_dir)}'])
        copy = self.driver.find_element(By.CSS_SELECTOR, '#farm-offline button.copy')
        copy.click()
        wait_for(lambda: copy.text in ('copied', 'selected'), 5, 'the copy button to answer')
        self.assertIn('save the job XML and send it later', self.driver.find_element(By.ID, 'farm-offline-after').text)
        self.driver.find_element(By.ID, 'save-offline').click()
        path = os.path.join(self.downloads, 'from-the-page.xml')
        wait_for(lambda: os.path.exists(path) and not glob.glob(path + '.crdownload'), 20, 'the saved XML')
        self.assertIn('<job kind="video" name="from-the-page">', read_text(path))

    def test_without_keys_the_notice_says_how_to_connect(self):
        # farm-client view without the farm's address and keys (a home without farm-client's settings).
        home = os.path.join(self.dir, 'home')
        os.makedirs(home)
        server = ViewServer(self.set_dir, log=os.path.join(self.dir, 'view-no-keys.log'), env=dict(ENV, HOME=home))
        try:
            self.open_page(server.url)
            wait_for(lambda: self.driver.find_element(By.ID, 'farm-status').get_attribute('data-state') == 'unconfigured', 30,
                     'the badge to say unconfigured (it says ' + self.driver.find_element(By.ID, 'farm-status').get_attribute('data-state') +
                     '; ' + read_text(server.log) + ')')
            small_video(self)
            self.driver.find_element(By.ID, 'submit-job').click()
            wait_for(lambda: self.driver.find_element(By.ID, 'farm-offline').is_displayed(), 30, 'the offline notice')
            self.assertIn('This page is not connected to a render farm', self.driver.find_element(By.ID, 'farm-offline-text').text)
            commands = self.driver.find_element(By.ID, 'farm-offline-commands').text.split('\n')
            self.assertEqual(commands[0], 'farm-client keygen ~/.config/volfarm/key')
            self.assertEqual(commands[-1], f'farm-client view {os.path.realpath(self.set_dir)}')
            # All but the last, run as they stand: a key pair, and settings farm-client reads.
            env = dict(ENV, HOME=home, PATH=os.path.dirname(program('client/farm-client')) + os.pathsep + ENV['PATH'])
            subprocess.run(['bash', '-c', '\n'.join(commands[:-1])], env=env, check=True, timeout=60, stdout=subprocess.DEVNULL)
            self.assertTrue(os.path.exists(os.path.join(home, '.config/volfarm/key/client.pub')))
            r = subprocess.run([program('client/farm-client'), 'list'], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, timeout=60)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn(os.path.join(home, '.config/volfarm/server.pub'), r.stdout, 'farm-client did not read the settings')
        finally:
            server.stop()

    def test_a_set_keeps_its_port_and_a_taken_port_is_not_shared(self):
        # The same folder viewed again gets the same address (the page's saved work is per address);
        # while one server holds it, a second one gets another port, and --port of a taken one is refused.
        port = int(self.server.url.rstrip('/').rsplit(':', 1)[1])
        second = ViewServer(self.set_dir, log=os.path.join(self.dir, 'view-second.log'))
        try:
            self.assertNotEqual(second.url, self.server.url)
        finally:
            second.stop()
        r = subprocess.run([program('client/farm-client'), 'view', self.set_dir, '--no-open', '--port', str(port), '--stop-after', '5'],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=30, env=ENV)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn(f'cannot listen on 127.0.0.1:{port}', r.stdout)

    def test_the_server_keeps_to_its_folders(self):
        base = self.server.url
        ok = urllib.request.urlopen(base + 'set/manifest.json', timeout=10)
        self.assertEqual(ok.status, 200)
        self.assertIn('application/json', ok.headers['Content-Type'])
        self.assertIn('text/javascript', urllib.request.urlopen(base + 'js/main.js', timeout=10).headers['Content-Type'])
        outside = os.path.join(self.dir, 'secret.txt')
        with open(outside, 'w') as f:
            f.write('not for the page')
        os.symlink(outside, os.path.join(self.set_dir, 'link.txt'))
        for path in ['set/../secret.txt', 'set/%2e%2e/secret.txt', 'set/..%2fsecret.txt', '../../etc/passwd',
                     'set/link.txt', '%2e%2e/%2e%2e/etc/passwd', 'set//etc/passwd']:
            with self.subTest(path=path):
                with self.assertRaises(urllib.error.HTTPError) as e:
                    urllib.request.urlopen(base + path, timeout=10)
                self.assertIn(e.exception.code, (400, 403, 404))
        # Another site in the same browser: a POST with its Origin, a DNS name rebound to us.
        for headers, method in [({'Origin': 'http://evil.example'}, 'POST'), ({'Host': 'evil.example'}, 'GET')]:
            with self.subTest(headers=headers):
                request = urllib.request.Request(base + ('api/submit' if method == 'POST' else 'set/manifest.json'),
                                                 data=b'<job/>' if method == 'POST' else None, headers=headers, method=method)
                with self.assertRaises(urllib.error.HTTPError) as e:
                    urllib.request.urlopen(request, timeout=10)
                self.assertEqual(e.exception.code, 403)


if __name__ == '__main__':
    unittest.main(verbosity=2)
