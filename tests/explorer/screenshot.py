"""Makes docs/explorer.png: a sample set rendered here (with units and a time
per step), the page in a 1280x720 window with three keyframes (two annotated),
the transfer function set, the path preview stopped where an annotation shows,
and the note after an export, in headless chromium.
  VOLFARM_BINARY_DIR=build/release VOLFARM_SOURCE_DIR=. /usr/bin/python3 tests/explorer/screenshot.py OUT.png"""

import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import explorer_harness as h  # noqa: E402

JOB = """<job kind="samples" name="taylor-green-tour">
  <dataset source="gen:taylor-green" resolution="64" timesteps="4" units="U/L" time-per-step="1" time-units="L/U"/>
  <transfer curves="5" sigma="0.05"/>
  <samples zenith-steps="5" azimuth-steps="12" pole-aware="true" width="200" height="200" jpeg-quality="92" depth="true"/>
</job>
"""


def main(out):
    folder = tempfile.mkdtemp(prefix='volfarm-explorer-shot-')
    with open(os.path.join(folder, 'samples.xml'), 'w') as f:
        f.write(JOB)
    h.run([h.program('worker/farm-render'), os.path.join(folder, 'samples.xml'), '-o', os.path.join(folder, 'set'), '--threads', '2'], timeout=900)
    server = h.ViewServer(os.path.join(folder, 'set'), ['--server', 'tcp://127.0.0.1:9', '--insecure', '--timeout', '1'])
    driver = h.chromium(folder)
    try:
        driver.set_window_size(1280, 720)
        driver.get(server.url)
        js = driver.execute_script
        js('localStorage.clear()')
        driver.get(server.url)
        h.wait_for(lambda: js('return !!window.explorer && window.explorer.loader.readyCount() === 4'), 120, 'the set')
        js("""const boxes = document.querySelectorAll('#curves .curve');
              [['#3060c0', 0.3], ['#40c0a0', 0.6], ['#f0f0f0', 0.2], ['#f0a030', 0.9], ['#e03020', 1]].forEach(([c, a], i) => {
                const color = boxes[i].querySelector('.curve-color'), alpha = boxes[i].querySelector('.curve-alpha');
                color.value = c; color.dispatchEvent(new Event('input')); alpha.value = a; alpha.dispatchEvent(new Event('input')); });""")
        for az, zen, slot, note, hold in [(30, 72, 0, '', 0), (110, 108, 1, 'the vortices roll up', 1), (200, 36, 3, 'decayed, from above', 1.5)]:
            js('Object.assign(window.explorer.camera, {azimuth: arguments[0], zenith: arguments[1]}); window.explorer.setSlot(arguments[2])', az, zen, slot)
            h.wait_for(lambda: js('return window.explorer.renderer.has(arguments[0])', slot), 60, 'a step')
            n = js('return window.explorer.keyframes.keyframes.length')
            js("document.getElementById('add-keyframe').click()")
            h.wait_for(lambda: js('return window.explorer.keyframes.keyframes.length') == n + 1, 20, 'the keyframe')
            item = f"document.querySelectorAll('#keyframes li.keyframe')[{n}]"
            if note:
                js(f"const a = {item}.querySelector('.annotation'); a.value = arguments[0]; a.dispatchEvent(new Event('input'))", note)
            js(f"const e = {item}.querySelector('.hold'); e.value = arguments[0]; e.dispatchEvent(new Event('input'))", str(hold))
        js("document.getElementById('export-job').click()")
        h.wait_for(lambda: js("return !document.getElementById('export-note').hidden"), 30, 'the export note')
        js("document.getElementById('preview-path').click()")
        js('window.explorer.preview.pause(); window.explorer.preview.seek(Math.round(window.explorer.preview.frames.length * 0.52))')
        h.wait_for(lambda: js("return !document.getElementById('subtitle').hidden"), 30, 'a subtitle')
        n = js('window.explorer.draw(); return window.explorer.frames')
        h.wait_for(lambda: js('return window.explorer.frames') > n, 20, 'the frame')
        driver.save_screenshot(out)
    finally:
        driver.quit()
        server.stop()


if __name__ == '__main__':
    main(os.path.abspath(sys.argv[1]))
