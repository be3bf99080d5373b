"""The explorer page in a real browser: Debian's chromium, headless, driven by
python3-selenium through chromium-driver. A test renders its own small sample
set with farm-render, serves it with `farm-client view --no-open`, and opens
the page. Everything listens on 127.0.0.1 on ports the system picks, and every
process is started with a time limit (--stop-after) so that none outlives a
killed test."""

import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

from selenium import webdriver
from selenium.webdriver.chrome.service import Service

BUILD = os.environ.get('VOLFARM_BINARY_DIR', '')
SOURCE = os.environ.get('VOLFARM_SOURCE_DIR', '')


def program(relative):
    return os.path.join(BUILD, relative)


ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT='1', OMPI_ALLOW_RUN_AS_ROOT_CONFIRM='1',
           OMPI_MCA_rmaps_base_oversubscribe='1')

# Pole-aware: rings at zenith 30, 90, 150 with 4, 8, 4 views (azimuth 0, 90,
# ... and 0, 45, ...), 3 time steps, 4 subranges, depth layers, 64x64 views.
SAMPLES_JOB = """<job kind="samples" name="explorer-test">
  <dataset source="gen:taylor-green" resolution="32" timesteps="3"/>
  <transfer curves="4" sigma="0.06"/>
  <samples zenith-steps="3" azimuth-steps="8" width="64" height="64" jpeg-quality="95" depth="true"
           pole-aware="true"/>
</job>
"""


def read_text(path):
    with open(path, encoding='utf-8') as f:
        return f.read()


def run(argv, timeout=300, **kw):
    r = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout, env=ENV, **kw)
    if r.returncode != 0:
        raise AssertionError(f"{' '.join(argv)} exited {r.returncode}:\n{r.stdout}")
    return r.stdout


def render_sample_set(folder, samples_job=SAMPLES_JOB, name='set'):
    job = os.path.join(folder, name + '.xml')
    with open(job, 'w') as f:
        f.write(samples_job)
    out = os.path.join(folder, name)
    run([program('worker/farm-render'), job, '-o', out, '--threads', '2'])
    return out


def png_rgb(path):
    """A PNG's pixels as bytes (RGB, top row first), read with ffmpeg."""
    return subprocess.run(['ffmpeg', '-loglevel', 'error', '-i', path, '-f', 'rawvideo', '-pix_fmt', 'rgb24', '-'],
                          stdout=subprocess.PIPE, check=True, timeout=60).stdout


def stop_process(process, seconds):
    """SIGTERM, then SIGKILL after `seconds`: our own child, by its id."""
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(seconds)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


class ViewServer:
    """farm-client view DIR --no-open, its address read from its log."""

    def __init__(self, set_dir, client_args=(), log=None, extra=(), env=None):
        self.log = log or os.path.join(os.path.dirname(set_dir), 'view.log')
        self.logfile = open(self.log, 'w')
        argv = [program('client/farm-client'), *client_args, 'view', set_dir, *extra, '--no-open', '--stop-after', '600']
        self.process = subprocess.Popen(argv, stdout=self.logfile, stderr=subprocess.STDOUT, env=env or ENV)
        found = lambda: re.search(r'explorer: (http://127\.0\.0\.1:\d+/)', read_text(self.log)) or self.process.poll() is not None
        try:
            wait_for(found, 120, 'farm-client view to print its address')
        except AssertionError:
            pass
        m = re.search(r'explorer: (http://127\.0\.0\.1:\d+/)', read_text(self.log))
        if not m:
            self.stop()
            raise AssertionError(f'farm-client view did not start:\n{read_text(self.log)}')
        self.url = m.group(1)

    def stop(self):
        stop_process(self.process, 10)
        self.logfile.close()


def chromium(download_dir):
    options = webdriver.ChromeOptions()
    options.binary_location = '/usr/bin/chromium'
    for a in ['--headless=new', '--no-sandbox', '--disable-gpu-sandbox', '--window-size=1280,1000',
              '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
              '--autoplay-policy=no-user-gesture-required', '--force-device-scale-factor=1']:
        options.add_argument(a)
    options.add_experimental_option('prefs', {'download.default_directory': download_dir,
                                              'download.prompt_for_download': False})
    options.set_capability('goog:loggingPrefs', {'browser': 'ALL'})  # the console, for tests that read it
    driver = webdriver.Chrome(service=Service('/usr/bin/chromedriver'), options=options)
    driver.set_page_load_timeout(60)
    driver.set_script_timeout(60)
    return driver


def wait_for(predicate, seconds=60, what='the condition'):
    end = time.time() + seconds
    while time.time() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f'timed out after {seconds} s waiting for {what}')


class PageTest(unittest.TestCase):
    """A rendered set (once per class), its server and a browser on the page."""

    samples_job = SAMPLES_JOB  # the set a class renders

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix='volfarm-explorer-')
        cls.set_dir = cls.make_set(cls.dir)
        cls.downloads = os.path.join(cls.dir, 'downloads')
        os.makedirs(cls.downloads)
        cls.server = ViewServer(cls.set_dir, cls.client_args())
        cls.driver = chromium(cls.downloads)

    @classmethod
    def tearDownClass(cls):
        cls.driver.quit()
        cls.server.stop()
        if not os.environ.get('VOLFARM_KEEP_TEST_FARM'):
            shutil.rmtree(cls.dir, ignore_errors=True)

    @classmethod
    def make_set(cls, folder):
        """The class's sample set: `samples_job` rendered into `folder`."""
        return render_sample_set(folder, cls.samples_job)

    @classmethod
    def client_args(cls):
        return ()

    def open_page(self, url=None, fresh=True):
        """Opens the page; `fresh`: without what an earlier test kept in the browser's local storage."""
        url = url or self.server.url
        if fresh:  # cleared from a light page of the same origin: a load of the explorer costs seconds
            self.driver.get(re.match(r'http://[^/]+/', url).group(0) + 'favicon.svg')
            self.js('localStorage.clear()')
        self.driver.get(url)
        try:
            wait_for(lambda: self.js('return !!window.explorer && window.explorer.loader.ready(0) && window.explorer.frames > 1'),
                     120, 'the page and its first time step')
        except AssertionError as e:
            state = self.js('return window.explorer ? {states: window.explorer.loader.states, frames: window.explorer.frames, '
                            'visibility: document.visibilityState} : {explorer: "none", ready: document.readyState}')
            raise AssertionError(f'{e}{self.page_message()}; {state}; console: {self.driver.get_log("browser")}') from None

    def set_window(self, width, height):
        """The browser window's outer size (the page gets what its frame leaves: about 143 px less in height)."""
        self.driver.set_window_size(width, height)
        wait_for(lambda: self.js('return window.outerWidth') == width, 10, f'a {width}x{height} window')

    def page_message(self):
        """The page's message and the problems it shows beside its controls, for assertions."""
        try:
            return ': ' + self.js("return document.getElementById('message').textContent") + \
                ''.join(f' [{k}] {v}' for k, v in self.problems().items())
        except Exception:
            return ''

    def problems(self):
        return self.js('return window.explorer ? window.explorer.problems.all() : {}')

    def js(self, script, *args):
        return self.driver.execute_script(script, *args)

    def redraw(self):
        """Draws and waits for the frame to be on the canvas."""
        n = self.js('window.explorer.draw(); return window.explorer.frames')
        wait_for(lambda: self.js('return window.explorer.frames') > n, 20, 'a frame')

    def canvas_pixels(self):
        """The canvas's RGB bytes, top row first, through a 2D canvas."""
        data = self.js("""
const c = document.getElementById('view');
const t = document.createElement('canvas');
t.width = c.width; t.height = c.height;
const g = t.getContext('2d');
g.drawImage(c, 0, 0);
const d = g.getImageData(0, 0, t.width, t.height).data;
const rgb = [];
for (let i = 0; i < d.length; i += 4) rgb.push(d[i], d[i + 1], d[i + 2]);
return [t.width, t.height, rgb];""")
        return data[0], data[1], bytes(data[2])
