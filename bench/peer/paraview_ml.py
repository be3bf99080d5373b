"""ParaView 5.11's ray casters on the orbit of issue 10, for bench/peer/compare_paraview.sh.

Run under pvbatch (VTK's OpenGL ray caster needs a display: xvfb-run gives Mesa
llvmpipe, so it runs on the CPU cores like volfarm):
  xvfb-run -a pvbatch paraview_ml.py orbit  --out DIR [--mapper gpu|cpu] [--shade]
  xvfb-run -a pvbatch paraview_ml.py frames --out DIR --steps 0.0625,0.5,1,2 [--repeats 5]
  pvbatch paraview_ml.py psnr --out DIR --images REFERENCE.png IMAGE.png ...

The scene is volfarm's examples/marschner-lobb-orbit.xml, without shading
unless --shade (then ParaView's Shade=1 with volfarm's Blinn-Phong headlight
coefficients: ambient 0.25, diffuse 0.65, specular 0.35, power 24):
Marschner-Lobb 256^3 (the same closed form and voxel positions as
farm/volume/generators.cpp, float32), 512x512, black background, volfarm's
camera (30 degree field of view, zoom 1.1, distance from the bounding sphere)
and its transfer function (6 Gaussian curves, sigma 0.025, curves 2 and 3 on)
sampled at 2048 points. Opacity is per voxel length (ScalarOpacityUnitDistance
1), as volfarm's. The sample distance is set on the mapper (ParaView's proxies
do not expose it), automatic adjustment off.
"""
import argparse
import json
import math
import os
import statistics
import sys
import time

import numpy as np
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderer, vtkRenderWindow, vtkVolume,
                                         vtkVolumeProperty, vtkWindowToImageFilter)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 (the OpenGL render window)
from vtkmodules.vtkRenderingVolume import vtkFixedPointVolumeRayCastMapper
from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkOpenGLGPUVolumeRayCastMapper

N = 256
SIZE = 512
FOV = 30.0
ZOOM = 1.1
ZENITH = 60.0


def marschner_lobb(n):
    """farm::MarschnerLobb on voxel i at -1 + 2 i / (n - 1), evaluated in double, stored as float."""
    c = -1.0 + 2.0 * np.arange(n, dtype=np.float64) / (n - 1)
    x, y = np.meshgrid(c, c, indexing="xy")  # [j, i]
    rho = np.cos(2.0 * math.pi * 6.0 * np.cos(math.pi * np.sqrt(x * x + y * y) / 2.0))
    z = np.sin(math.pi * c / 2.0)
    v = (1.0 - z[:, None, None] + 0.25 * (1.0 + rho[None, :, :])) / (2.0 * 1.25)  # [k, j, i]
    return v.astype(np.float32)


def hex_color(h):
    return tuple(int(h[i:i + 2], 16) / 255.0 for i in (1, 3, 5))


def default_curve_color(i, n):
    ramp = [(0.267, 0.005, 0.329), (0.230, 0.322, 0.546), (0.128, 0.567, 0.551), (0.369, 0.789, 0.383),
            (0.993, 0.906, 0.144)]
    t = i / (n - 1) * 4.0 if n > 1 else 2.0
    k = min(int(t), 3)
    return tuple(a + (b - a) * (t - k) for a, b in zip(ramp[k], ramp[k + 1]))


def volfarm_transfer(curves=6, sigma=0.025, ranges=((2, "#3a7bd5", 0.15), (3, "#f4a261", 0.9))):
    """farm::GaussianTransfer as farm/render/frame_setup.cpp builds it from the keyframe's ranges."""
    colors = [default_curve_color(i, curves) for i in range(curves)]
    alphas = [0.0] * curves
    for i, c, a in ranges:
        colors[i], alphas[i] = hex_color(c), a
    centre = [(i + 1) / (curves + 1) for i in range(curves)]

    def opacity(x):
        return min(1.0, sum(a * math.exp(-(x - c) ** 2 / (2 * sigma * sigma)) for a, c in zip(alphas, centre)))

    def color(x):
        if x <= centre[0]:
            return colors[0]
        if x >= centre[-1]:
            return colors[-1]
        f = x * (curves + 1) - 1.0
        i = min(int(f), curves - 2)
        t = f - i
        return tuple(a + (b - a) * t for a, b in zip(colors[i], colors[i + 1]))

    return opacity, color


def make_scene(mapper_kind, step, shade=False):
    data = marschner_lobb(N)
    lo, hi = float(data.min()), float(data.max())
    image = vtkImageData()
    image.SetDimensions(N, N, N)
    image.SetSpacing(1, 1, 1)
    image.SetOrigin(0, 0, 0)
    arr = numpy_support.numpy_to_vtk(data.ravel(), deep=True)
    arr.SetName("value")
    image.GetPointData().SetScalars(arr)

    opacity, color = volfarm_transfer()
    otf, ctf = vtkPiecewiseFunction(), vtkColorTransferFunction()
    for s in range(2048):
        x = s / 2047.0
        v = lo + (hi - lo) * x
        otf.AddPoint(v, opacity(x))
        ctf.AddRGBPoint(v, *color(x))
    prop = vtkVolumeProperty()
    prop.SetScalarOpacity(otf)
    prop.SetColor(ctf)
    prop.SetInterpolationTypeToLinear()
    if shade:
        # ParaView's Shade=1: VTK's gradient of the scalar field, lit by the
        # renderer's headlight, with farm::BlinnPhong's coefficients.
        prop.ShadeOn()
        prop.SetAmbient(0.25)
        prop.SetDiffuse(0.65)
        prop.SetSpecular(0.35)
        prop.SetSpecularPower(24.0)
    else:
        prop.ShadeOff()
    prop.SetScalarOpacityUnitDistance(1.0)

    if mapper_kind == "gpu":
        mapper = vtkOpenGLGPUVolumeRayCastMapper()
        mapper.SetUseJittering(False)
    else:
        mapper = vtkFixedPointVolumeRayCastMapper()
        mapper.SetNumberOfThreads(os.cpu_count() or 2)
        mapper.SetImageSampleDistance(1.0)
        mapper.SetInteractiveSampleDistance(step)
    mapper.SetAutoAdjustSampleDistances(False)
    mapper.SetSampleDistance(step)
    mapper.SetInputData(image)
    mapper.SetBlendModeToComposite()
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    ren = vtkRenderer()
    ren.SetBackground(0, 0, 0)
    ren.AddVolume(volume)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(True)
    win.SetSize(SIZE, SIZE)
    win.SetMultiSamples(0)
    win.AddRenderer(ren)
    return win, ren


def place_camera(ren, azimuth):
    """farm::Camera: the eye on the bounding sphere's view cone, upright frame (roll 0)."""
    th, ph = math.radians(ZENITH), math.radians(azimuth)
    er = (math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th))
    up = (-math.cos(th) * math.cos(ph), -math.cos(th) * math.sin(ph), math.sin(th))
    centre = (N - 1) / 2.0
    radius = math.sqrt(3.0) * N / 2.0
    distance = radius / math.sin(math.radians(FOV / 2))
    cam = ren.GetActiveCamera()
    cam.SetFocalPoint(centre, centre, centre)
    cam.SetPosition(*(centre + e * distance for e in er))
    cam.SetViewUp(*up)
    cam.SetViewAngle(2 * math.degrees(math.atan(math.tan(math.radians(FOV / 2)) / ZOOM)))
    ren.ResetCameraClippingRange()


def grab(win):
    w2i = vtkWindowToImageFilter()
    w2i.SetInput(win)
    w2i.SetInputBufferTypeToRGB()
    w2i.ReadFrontBufferOff()
    w2i.Update()
    return w2i


def write_png(w2i, path):
    wr = vtkPNGWriter()
    wr.SetInputConnection(w2i.GetOutputPort())
    wr.SetFileName(path)
    wr.Write()


def orbit(args):
    """The 36-frame orbit to PNG frames (ParaView writes no H.264 itself: the driver encodes them)."""
    t0 = time.perf_counter()
    win, ren = make_scene(args.mapper, 0.5, args.shade)
    t1 = time.perf_counter()
    frames = 36
    for f in range(frames):
        place_camera(ren, 350.0 * f / (frames - 1))
        win.Render()
        write_png(grab(win), os.path.join(args.out, "frame_%03d.png" % f))
    t2 = time.perf_counter()
    print(json.dumps({"mapper": args.mapper, "shade": args.shade, "setup_s": t1 - t0, "frames_s": t2 - t1, "frames": frames}))


def frames(args):
    """One view of the orbit at each step: a PNG per step and the fastest (and median) time of a frame (render + read back)."""
    out = []
    for step in [float(s) for s in args.steps.split(",")]:
        win, ren = make_scene(args.mapper, step, args.shade)
        place_camera(ren, 30.0)
        win.Render()  # the first render uploads the volume
        times = []
        for _ in range(args.repeats if step >= 0.25 else 1):
            t = time.perf_counter()
            win.Render()
            w2i = grab(win)
            times.append(time.perf_counter() - t)
        path = os.path.join(args.out, "%s_step_%g.png" % (args.mapper, step))
        write_png(w2i, path)
        out.append({"mapper": args.mapper, "step": step, "s_per_frame": min(times), "s_median": statistics.median(times),
                    "png": path})
        win.Finalize()
    print(json.dumps(out))


def psnr(args):
    """PSNR of 8-bit RGB images against the first one, as one JSON list (the same code for both renderers)."""
    from vtkmodules.vtkIOImage import vtkPNGReader

    def pixels(path):
        r = vtkPNGReader()
        r.SetFileName(path)
        r.Update()
        a = numpy_support.vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())
        return a[:, :3].astype(np.float64) / 255.0

    ref = pixels(args.images[0])
    out = []
    for path in args.images[1:]:
        rmse = math.sqrt(float(np.mean((pixels(path) - ref) ** 2)))
        out.append({"png": path, "rmse": rmse, "psnr_db": 20 * math.log10(1 / rmse) if rmse > 0 else float("inf")})
    print(json.dumps(out))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=["orbit", "frames", "psnr"])
    p.add_argument("--out", required=True)
    p.add_argument("--mapper", choices=["gpu", "cpu"], default="gpu")
    p.add_argument("--steps", default="0.0625,0.5,1,2")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--images", nargs="+", default=[])
    p.add_argument("--shade", action="store_true", help="Shade=1 (volfarm's <effects shading=\"phong\"/>)")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    {"orbit": orbit, "frames": frames, "psnr": psnr}[a.mode](a)


if __name__ == "__main__":
    sys.exit(main())
