"""Open a crushing run in ParaView with a useful default view: particles coloured by fragment,
the crack network drawn over them in black, walls in grey, at the last frame.

In the ParaView GUI: View > Python Shell > Run Script, after setting RUN_DIR below, or
    paraview --script=output/paraview/open_run.py        (RUN_DIR from the environment)
Headless picture:
    RUN_DIR=runs/oedometer pvpython output/paraview/open_run.py --screenshot end.png
Reads RUN_DIR/vtk/{particles,cracks,walls}.pvd written by `fracture run` (output/src/assembly_frames.cpp).
Written against ParaView 5.11's paraview.simple (Debian 12); see docs/output.md.
"""
import os
import sys

from paraview.simple import (ColorBy, GetActiveViewOrCreate, GetAnimationScene,
                             GetColorTransferFunction, PVDReader, Render, ResetCamera,
                             SaveScreenshot, Show)

RUN_DIR = os.environ.get("RUN_DIR", "runs/oedometer")


def open_run(run_dir):
    vtk = os.path.join(run_dir, "vtk")
    view = GetActiveViewOrCreate("RenderView")
    view.InteractionMode = "2D"
    view.OrientationAxesVisibility = 0

    particles = PVDReader(registrationName="particles", FileName=os.path.join(vtk, "particles.pvd"))
    shown = Show(particles, view)
    ColorBy(shown, ("CELLS", "fragment_id"))
    lut = GetColorTransferFunction("fragment_id")
    lut.ApplyPreset("Rainbow Uniform", True)
    shown.SetScalarBarVisibility(view, False)
    shown.EdgeColor = [0.35, 0.35, 0.35]
    shown.SetRepresentationType("Surface With Edges")

    cracks = PVDReader(registrationName="cracks", FileName=os.path.join(vtk, "cracks.pvd"))
    crack_view = Show(cracks, view)
    crack_view.ColorArrayName = ["CELLS", ""]
    crack_view.AmbientColor = [0.0, 0.0, 0.0]
    crack_view.DiffuseColor = [0.0, 0.0, 0.0]
    crack_view.LineWidth = 3.0

    walls = PVDReader(registrationName="walls", FileName=os.path.join(vtk, "walls.pvd"))
    wall_view = Show(walls, view)
    wall_view.ColorArrayName = ["CELLS", ""]
    wall_view.DiffuseColor = [0.6, 0.6, 0.6]

    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    scene.AnimationTime = particles.TimestepValues[-1] if particles.TimestepValues else 0.0
    ResetCamera(view)
    Render(view)
    return view


if __name__ == "__main__":
    active_view = open_run(RUN_DIR)
    if "--screenshot" in sys.argv:
        SaveScreenshot(sys.argv[sys.argv.index("--screenshot") + 1], active_view,
                       ImageResolution=[1200, 1100])
