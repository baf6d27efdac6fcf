"""The README's ParaView picture, made by ParaView itself (Debian's `paraview`; `scripts/install.sh
--paraview` installs it): opens a run's fields_lab.xdmf (tumblers) or fields.xdmf, colours the last time
by a field, clips to the granular material (phi >= 1/2) and saves a PNG. Run it under a virtual display:

    xvfb-run -a pvpython benchmarks/paraview_picture.py RUN_DIR OUT.png [--field NAME] [--frame lab]

The field is, by default, u_lab where the file has it (tumblers) and u otherwise (silos).

Not a test: it checks what a user sees, the single grid with every field (a missing array or a
per-field block makes it fail).
"""
import argparse
import sys
from pathlib import Path

from paraview import simple as pv

ap = argparse.ArgumentParser()
ap.add_argument("run_dir")
ap.add_argument("png")
ap.add_argument("--field", default=None, help="the field to colour by (default: u_lab, or u where there is none)")
ap.add_argument("--frame", default="lab", choices=["lab", "solver"])
a = ap.parse_args()

run = Path(a.run_dir)
path = run / ("fields_lab.xdmf" if a.frame == "lab" and (run / "fields_lab.xdmf").is_file() else "fields.xdmf")
reader = pv.XDMFReader(FileNames=[str(path)])
reader.UpdatePipelineInformation()
times = reader.TimestepValues
times = list(times) if hasattr(times, "__len__") else [times]
last = float(times[-1])
reader.UpdatePipeline(last)
arrays = reader.PointData.keys()
if a.field is None:
    a.field = "u_lab" if "u_lab" in arrays else "u"
for needed in ("phi", a.field):
    if needed not in arrays:
        sys.exit(f"{path}: no point array {needed!r} on the grid (arrays: {list(arrays)})")
granular = pv.Clip(Input=reader, ClipType="Scalar", Scalars=["POINTS", "phi"], Value=0.5)
granular.Invert = 0                                   # keep phi >= 1/2: the granular material
view = pv.CreateRenderView()
view.ViewSize = [900, 700]
view.ViewTime = last
view.OrientationAxesVisibility = 0
outline = pv.Show(reader, view)
outline.SetRepresentationType("Feature Edges")
outline.AmbientColor = outline.DiffuseColor = [0.3, 0.3, 0.3]
shown = pv.Show(granular, view)
pv.ColorBy(shown, ("POINTS", a.field, "Magnitude"))
shown.RescaleTransferFunctionToDataRange(True, False)
shown.SetScalarBarVisibility(view, True)
bar = pv.GetScalarBar(pv.GetColorTransferFunction(a.field), view)
bar.Title = f"|{a.field}| (m/s)" if a.field.startswith("u") else a.field
bar.ComponentTitle = ""
view.CameraPosition = [0, 0, 1]
view.CameraFocalPoint = [0, 0, 0]
view.CameraViewUp = [0, 1, 0]
view.ResetCamera()
pv.Render(view)
pv.SaveScreenshot(a.png, view, ImageResolution=[900, 700])
print(f"{a.png}: {path.name} at t = {last:g} s, {a.field} on phi >= 1/2; arrays {sorted(arrays)}")
