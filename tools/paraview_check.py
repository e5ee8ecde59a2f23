# Opens a Horizon XDMF series in ParaView (pvpython), checks steps, arrays, bounds and ranges, saves a slice PNG.
"""Usage: pvpython --force-offscreen-rendering tools/paraview_check.py FIELDS.xmf [--range LO HI] [--png FILE]
   (or: xvfb-run -a pvpython tools/paraview_check.py FIELDS.xmf)

Reads FIELDS.xmf with ParaView's XDMFReader and compares with what the XML itself declares: the number of time
steps and their values, the point-array names, the bounds (origin + (dims - 1) spacing) and the point count. Checks
that every array is finite at the first and last step and, with --range, that u lies in [LO, HI]. Saves a PNG of the
slice through the grid centre normal to y (default FIELDS_slice.png). Exit 0 when all checks pass, 1 otherwise.
"""
import math
import os
import sys
import xml.etree.ElementTree as ET

from paraview.simple import (ColorBy, GetActiveViewOrCreate, GetAnimationScene, OpenDataFile, ResetCamera,
                             SaveScreenshot, Show, Slice, UpdatePipeline, XDMFReader)
from paraview import servermanager


def declared(xmf):
    root = ET.parse(xmf).getroot()
    grids = [g for g in root.iter("Grid") if g.get("GridType") == "Uniform"]
    times = [float(g.find("Time").get("Value")) for g in grids]
    g0 = grids[0]
    dims = [int(v) for v in g0.find("Topology").get("Dimensions").split()]  # z y x (XDMF order)
    items = {d.get("Name"): [float(v) for v in d.text.split()] for d in g0.find("Geometry").iter("DataItem")}
    origin, spacing = items["Origin"], items["Spacing"]  # z y x as well for ORIGIN_DXDYDZ in 3D ... see below
    arrays = [a.get("Name") for a in g0.iter("Attribute")]
    return times, dims, origin, spacing, arrays


def main(argv):
    args = [a for a in argv]
    if not args:
        print(__doc__)
        return 2
    xmf = args.pop(0)
    lo = hi = None
    png = os.path.splitext(xmf)[0] + "_slice.png"
    while args:
        a = args.pop(0)
        if a == "--range":
            lo, hi = float(args.pop(0)), float(args.pop(0))
        elif a == "--png":
            png = args.pop(0)
        else:
            print("unknown argument", a)
            return 2
    problems = []
    times, dims, origin, spacing, arrays = declared(xmf)
    reader = XDMFReader(FileNames=[xmf])
    reader.UpdatePipelineInformation()
    pv_times = list(reader.TimestepValues) if reader.TimestepValues else []
    if len(pv_times) != len(times):
        problems.append(f"ParaView sees {len(pv_times)} time steps, the file declares {len(times)}")
    elif any(abs(a - b) > 1e-12 * max(1.0, abs(b)) for a, b in zip(pv_times, times)):
        problems.append(f"time values differ: {pv_times} vs {times}")
    pv_arrays = list(reader.PointData.keys())
    if sorted(pv_arrays) != sorted(arrays):
        problems.append(f"point arrays {pv_arrays}, the file declares {arrays}")
    # Geometry: XDMF lists dimensions, origin and spacing slowest axis first (z, y, x).
    n = len(dims)
    o = list(reversed(origin))
    s = list(reversed(spacing))
    d = list(reversed(dims))
    want = []
    for a in range(3):
        if a < n:
            want += [o[a], o[a] + (d[a] - 1) * s[a]]
        else:
            want += [0.0, 0.0]
    for t in ([pv_times[0], pv_times[-1]] if pv_times else [None]):
        if t is None:
            UpdatePipeline(proxy=reader)
        else:
            UpdatePipeline(time=t, proxy=reader)
        info = reader.GetDataInformation()
        bounds = list(info.GetBounds())
        if any(abs(a - b) > 1e-9 * max(1.0, abs(b)) for a, b in zip(bounds, want)):
            problems.append(f"t = {t}: bounds {bounds}, expected {want}")
        npts = info.GetNumberOfPoints()
        if npts != math.prod(dims):
            problems.append(f"t = {t}: {npts} points, expected {math.prod(dims)}")
        for name in pv_arrays:
            r = reader.PointData[name].GetRange()
            if not all(math.isfinite(v) for v in r):
                problems.append(f"t = {t}: {name} has non-finite values (range {r})")
            if name == "u" and lo is not None and (r[0] < lo or r[1] > hi):
                problems.append(f"t = {t}: u range {r} outside [{lo}, {hi}]")
            print(f"t = {t:.6g}: {name} range [{r[0]:.6g}, {r[1]:.6g}]")
        print(f"t = {t:.6g}: bounds {['%.6g' % b for b in bounds]}, {npts} points")
    # The reader checks are complete: report them before rendering, which needs a working X/GL display.
    for p in problems:
        print("FAIL:", p)
    print("paraview_check: data", "ok" if not problems else f"{len(problems)} problem(s)")
    sys.stdout.flush()
    if problems:
        return 1
    # A slice through the centre, normal to y (2D: the plane itself), at the last step.
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [800, 600]
    if pv_times:
        GetAnimationScene().AnimationTime = pv_times[-1]
        view.ViewTime = pv_times[-1]
    src = reader
    if n == 3:
        src = Slice(Input=reader)
        src.SliceType = "Plane"
        src.SliceType.Origin = [(want[0] + want[1]) / 2, (want[2] + want[3]) / 2, (want[4] + want[5]) / 2]
        src.SliceType.Normal = [0, 1, 0]
    disp = Show(src, view)
    ColorBy(disp, ("POINTS", "u"))
    disp.RescaleTransferFunctionToDataRange(True, False)
    disp.SetScalarBarVisibility(view, True)
    view.CameraPosition = [0, -10, 0] if n == 3 else [0, 0, 10]
    view.CameraFocalPoint = [0, 0, 0]
    view.CameraViewUp = [0, 0, 1] if n == 3 else [0, 1, 0]
    ResetCamera(view)
    SaveScreenshot(png, view, ImageResolution=[800, 600])
    if not os.path.exists(png) or os.path.getsize(png) == 0:
        problems.append(f"no screenshot written to {png}")
    print(f"ParaView {servermanager.vtkSMProxyManager.GetParaViewSourceVersion()}: {len(pv_times)} steps, arrays "
          f"{pv_arrays}, slice picture {png}")
    for p in problems:
        print("FAIL:", p)
    print("paraview_check:", "ok" if not problems else f"{len(problems)} problem(s)")
    return 0 if not problems else 1


if __name__ == "__main__":
    code = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    # Skip ParaView's teardown: under Xvfb its GL context release raises a GLXBadContext X error that would
    # replace the exit status (the checks and the screenshot are complete at this point).
    os._exit(code)
