"""The explorer on a real scan, as a user takes it, and what the farm makes of it:
the ITK T1 head (Debian's insighttoolkit5-examples) imported with farm-convert,
a samples job rendered from it, the page used in a 1024x700, a 1280x720 and a
1920x1080 window (one keyframe made in each, kept across the reloads), the
video job exported from the page and rendered by farm-render, and each
keyframe compared three ways: the page's canvas (one canvas pixel per view
pixel), farm-render's image of the same keyframe (PNG), and the video's frame
on it (H.264). Writes OUT/page-WxH.png, the side-by-side OUT/scan-tour.png
and prints a table of PSNR and 99th-percentile errors.
  VOLFARM_BINARY_DIR=build/release VOLFARM_SOURCE_DIR=. /usr/bin/python3 tests/explorer/scan_tour.py OUT"""

import base64
import glob
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import explorer_harness as h  # noqa: E402

T1 = '/usr/share/doc/insighttoolkit5-examples/examples/Data/KmeansTest_T1UCharRaw.nii.gz'
SIZE = 256
SAMPLES = f"""<job kind="samples" name="t1-head-tour">
  <dataset source="vdb" path="t1.vdb" grid="t1" units="a.u."/>
  <quality step="0.5"/>
  <transfer curves="6" sigma="0.04"/>
  <samples zenith-steps="5" azimuth-steps="12" width="{SIZE}" height="{SIZE}" jpeg-quality="90" depth="true"/>
</job>
"""
# The head's colours (examples/t1-head.xml): skin, fat, bright tissue.
RANGES = [('#000000', 0), ('#c89070', 0.015), ('#d8a070', 0.05), ('#f0d090', 0.5), ('#fff4d0', 0.9), ('#ffffff', 0)]
# One keyframe per window size: (ring index, view index, zoom, annotation, hold).
KEYFRAMES = [((1024, 700), 2, 1, 1.0, 'The T1 head from the side', 1.5),
             ((1280, 720), 1, 4, 1.3, 'Closer, from above the ear', 1.5),
             ((1920, 1080), 3, 8, 1.0, 'From behind and below', 1.5)]


def rgb_png(path):
    """(width, height, bytes) of a PNG, through ffprobe and ffmpeg."""
    probe = json.loads(subprocess.run(['ffprobe', '-v', 'error', '-show_streams', '-of', 'json', path],
                                      stdout=subprocess.PIPE, check=True).stdout)['streams'][0]
    return probe['width'], probe['height'], h.png_rgb(path)


def compare(a, b):
    """PSNR (dB) and the 99th percentile of the absolute error (8-bit steps) between two RGB images."""
    d = sorted(abs(x - y) for x, y in zip(a, b))
    mse = sum(x * x for x in d) / len(d)
    return (99.0 if mse == 0 else 10 * math.log10(255 ** 2 / mse)), d[int(0.99 * (len(d) - 1))]


def main(out):
    os.makedirs(out, exist_ok=True)
    work = tempfile.mkdtemp(prefix='volfarm-scan-tour-')
    h.run([h.program('tools/farm-convert'), T1, '-o', os.path.join(work, 't1.vdb'), '--grid', 't1'])
    with open(os.path.join(work, 'samples.xml'), 'w') as f:
        f.write(SAMPLES)
    h.run([h.program('worker/farm-render'), os.path.join(work, 'samples.xml'), '-o', os.path.join(work, 'set'), '--threads', '2'],
          timeout=1800)
    downloads = os.path.join(work, 'downloads')
    os.makedirs(downloads)
    server = h.ViewServer(os.path.join(work, 'set'), ['--server', 'tcp://127.0.0.1:9', '--insecure', '--timeout', '1'])
    driver = h.chromium(downloads)
    js = driver.execute_script
    try:
        driver.get(server.url)
        js('localStorage.clear()')
        for n, ((w, hh), ring, view, zoom, note, hold) in enumerate(KEYFRAMES):
            driver.set_window_size(w, hh)
            driver.get(server.url)  # a reload: the keyframes made so far come back
            h.wait_for(lambda: js('return !!window.explorer && window.explorer.loader.ready(0) && window.explorer.frames > 1'), 120, 'the page')
            assert js('return window.explorer.keyframes.keyframes.length') == n, 'the keyframes did not survive the reload'
            if n == 0:
                js("""const boxes = document.querySelectorAll('#curves .curve');
                      arguments[0].forEach(([c, a], i) => {
                        const color = boxes[i].querySelector('.curve-color'), alpha = boxes[i].querySelector('.curve-alpha');
                        color.value = c; color.dispatchEvent(new Event('input')); alpha.value = a; alpha.dispatchEvent(new Event('input')); });""",
                   RANGES)
            else:
                js('window.explorer.showKeyframe(window.explorer.keyframes.keyframes[arguments[0] - 1])', n)
            # The camera on a sampled view (as a drag that stops on one).
            js("""const r = window.explorer.manifest.rings[arguments[0]];
                  Object.assign(window.explorer.camera, {azimuth: r.azimuths[arguments[1]], zenith: r.zenith});
                  window.explorer.setZoom(arguments[2]);""", ring, view, zoom)
            frames = js('return window.explorer.frames')
            h.wait_for(lambda: js('return window.explorer.frames') > frames, 20, 'the view')
            js("document.getElementById('add-keyframe').click()")
            h.wait_for(lambda: js('return window.explorer.keyframes.keyframes.length') == n + 1, 20, 'the keyframe')
            item = f"document.querySelectorAll('#keyframes li.keyframe')[{n}]"
            js(f"const a = {item}.querySelector('.annotation'); a.value = arguments[0]; a.dispatchEvent(new Event('input'))", note)
            js(f"const e = {item}.querySelector('.hold'); e.value = arguments[0]; e.dispatchEvent(new Event('input'))", str(hold))
            js("document.getElementById('video-name').value = 't1-head-tour'; document.getElementById('video-name').dispatchEvent(new Event('input'))")
            for k, v in [('video-width', SIZE), ('video-height', SIZE), ('video-duration', 8)]:
                js("const e = document.getElementById(arguments[0]); e.value = arguments[1]; e.dispatchEvent(new Event('input'))", k, str(v))
            h.wait_for(lambda: js('return window.explorer.store.pending === null'), 10, 'the work saved')
            driver.save_screenshot(os.path.join(out, f'page-{w}x{hh}.png'))
        js("document.getElementById('export-job').click()")
        job = os.path.join(downloads, 't1-head-tour.xml')
        h.wait_for(lambda: os.path.exists(job) and not glob.glob(job + '.crdownload'), 30, 'the job XML')
        driver.save_screenshot(os.path.join(out, 'page-exported.png'))
        # Each keyframe on the page at one canvas pixel per view pixel.
        js(f"const s = document.getElementById('stage'); s.style.width = '{SIZE}px'; s.style.height = '{SIZE}px';")
        pages = []
        for n in range(len(KEYFRAMES)):
            js('window.explorer.showKeyframe(window.explorer.keyframes.keyframes[arguments[0]])', n)
            frames = js('window.explorer.draw(); return window.explorer.frames')
            h.wait_for(lambda: js('return window.explorer.frames') > frames, 20, 'the keyframe drawn')
            data = js("return document.getElementById('view').toDataURL('image/png')")
            path = os.path.join(work, f'page-{n}.png')
            with open(path, 'wb') as f:
                f.write(base64.b64decode(data.split(',', 1)[1]))
            pages.append(path)
    finally:
        driver.quit()
        server.stop()

    # The farm: the video, and each keyframe as an image job.
    shutil.copy(os.path.join(work, 't1.vdb'), downloads)
    video = os.path.join(work, 't1-head-tour.mkv')
    h.run([h.program('worker/farm-render'), job, '-o', video, '--threads', '2'], timeout=1800)
    path = json.loads(h.run([h.program('tests/explorer/explorer_frame_path'), job]))['frames']
    text = h.read_text(job)
    images, frames, rows = [], [], []
    for n in range(len(KEYFRAMES)):
        # The middle of the keyframe's hold: frames of its segment that show it as it is.
        k = [f for f in range(len(path)) if path[f]['segment'] == n]
        hold = [f for f in k if abs(path[f]['zoom'] - path[k[0]]['zoom']) < 1e-6 and path[f]['azimuth'] == path[k[0]]['azimuth']]
        index = hold[len(hold) // 2]
        frame = os.path.join(work, f'frame-{n}.png')
        subprocess.run(['ffmpeg', '-loglevel', 'error', '-y', '-i', video, '-vf', f'select=eq(n\\,{index})', '-frames:v', '1', frame],
                       check=True, timeout=120)
        frames.append(frame)
        image_job = os.path.join(downloads, f'keyframe-{n}.xml')
        keyframe = re.findall(r'<keyframe .*?</keyframe>', text, re.S)[n]
        head = text[:text.index('<video')]
        with open(image_job, 'w') as f:
            f.write(head.replace('kind="video"', 'kind="image"') + f'<image width="{SIZE}" height="{SIZE}" format="png"/>\n  ' + keyframe + '\n</job>\n')
        image = os.path.join(work, f'image-{n}.png')
        h.run([h.program('worker/farm-render'), image_job, '-o', image, '--threads', '2'], timeout=600)
        images.append(image)
        p, i, v = rgb_png(pages[n])[2], rgb_png(image)[2], rgb_png(frame)[2]
        rows.append((n, index, compare(p, i), compare(v, i), compare(p, v)))
    print('| keyframe | video frame | page vs farm-render image: PSNR, p99 | video frame vs image | page vs video frame |')
    print('| --- | --- | --- | --- | --- |')
    for n, index, pi, vi, pv in rows:
        print(f'| {n + 1} | {index} | {pi[0]:.1f} dB, {pi[1]} | {vi[0]:.1f} dB, {vi[1]} | {pv[0]:.1f} dB, {pv[1]} |')

    # The side by side: a row per keyframe, the page | farm-render's image | the video's frame.
    font = '/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf'
    inputs, filters = [], []
    for n in range(len(KEYFRAMES)):
        for c, path_ in enumerate([pages[n], images[n], frames[n]]):
            inputs += ['-i', path_]
            label = ['the page (explorer)', 'farm-render image', f'video frame {rows[n][1]}'][c]
            if c == 0:
                label = f'keyframe {n + 1} on the page'
            filters.append(f'[{3 * n + c}:v]format=rgb24,pad=iw+8:ih+28:4:24:color=0x15171a,'
                           f"drawtext=fontfile={font}:text='{label}':x=6:y=5:fontsize=14:fontcolor=0xe4e6e8[c{3 * n + c}]")
        filters.append(''.join(f'[c{3 * n + c}]' for c in range(3)) + f'hstack=inputs=3[r{n}]')
    filters.append(''.join(f'[r{n}]' for n in range(len(KEYFRAMES))) + f'vstack=inputs={len(KEYFRAMES)}')
    subprocess.run(['ffmpeg', '-loglevel', 'error', '-y', *inputs, '-filter_complex', ';'.join(filters), '-frames:v', '1',
                    os.path.join(out, 'scan-tour.png')], check=True, timeout=120)
    print('wrote', os.path.join(out, 'scan-tour.png'), 'and the page screenshots; work in', work)


if __name__ == '__main__':
    main(os.path.abspath(sys.argv[1]))
