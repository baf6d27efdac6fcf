"""Where a case lies outside the range the model describes: warnings given before anything is meshed
(`granflow check` prints them, a run logs them and keeps them in summary.json). A warning does not stop
a run: the case is valid input, its answer is just not one the model was built or validated for.

Tumblers: the Froude number Fr = Omega^2 R / g (R the wall's largest radius about the axis) classes the
transverse motion (Mellmann 2001, Powder Technol. 118, 251-270; thesis section 3.1). The model is a dense,
continuous flow under a free surface: the rolling and cascading motions. Slower than rolling the bed
slumps in discrete avalanches, faster than cascading grains leave the bed in free flight (cataracting),
and at Fr >= 1 the bed rides round with the wall (centrifuging).

Silos: an orifice only a few grains wide jams with arches that a continuum does not form. Zuriguel et
al. (2005, Phys. Rev. E 71, 051303) measured the mean discharge between jams of spheres diverging at an
orifice of about 5 grain diameters; Janda et al. (2008, EPL 84, 44002) found jams in 2D at any size,
exponentially rarer with it."""
from __future__ import annotations

import math
from typing import List

from .geometry import scene_outline

# upper bounds of Fr for each motion (Mellmann 2001 table 1; thesis 3.1: rolling 1e-4 < Fr < 1e-2, the
# S-shaped cascading surface above 1e-2; the thesis's drums ran 9e-4 to 9e-2)
MOTIONS = ((1e-4, "slumping"), (1e-2, "rolling"), (1e-1, "cascading"), (1.0, "cataracting"),
           (math.inf, "centrifuging"))
JAMMING_WIDTH = 5.0          # outlet width over grain diameter below which jams are frequent (Zuriguel 2005)

WHY = {"at rest": "the bed only settles, with no transverse motion to predict",
       "slumping": "it slumps in discrete avalanches, where the model's flow is continuous",
       "cataracting": "grains leave it in free flight, which a dense-flow model does not describe",
       "centrifuging": "it rides round with the wall, with no free-surface flow"}


def froude_number(case) -> float:
    """Fr = Omega^2 R / g of a tumbler: the centrifugal acceleration at its wall over gravity."""
    radius = scene_outline(case).farthest_from_origin()
    return case.operation.rotation_speed ** 2 * radius / case.physics.gravity


def tumbler_motion(froude: float) -> str:
    """Mellmann's (2001) name for the transverse motion at this Froude number (none at rest)."""
    if froude == 0:
        return "at rest"
    return next(name for bound, name in MOTIONS if froude < bound)


def case_warnings(case) -> List[str]:
    """What the case asks of the model outside its range, one sentence each naming the key."""
    out = []
    if case.is_tumbler:
        fr = froude_number(case)
        motion = tumbler_motion(fr)
        if motion in WHY:
            out.append(f"operation.rotation_speed {case.operation.rotation_speed:g} rad/s gives a Froude number "
                       f"Omega^2 R/g = {fr:.3g}, {'a bed at rest' if fr == 0 else f'a {motion} bed (Mellmann 2001)'}: "
                       f"{WHY[motion]}; the model is "
                       f"built for rolling and cascading beds, {MOTIONS[0][0]:g} <= Fr < {MOTIONS[2][0]:g}")
    elif case.is_silo:
        width, d = scene_outline(case).outlet()[1], case.material.diameter
        if width < JAMMING_WIDTH * d:
            key = "scene.geometry.outlet_width" if case.scene.family != "gmsh" else "scene.geometry.file"
            out.append(f"{key}: the outlet, {width:g} m, is {width / d:.3g} grain diameters wide "
                       f"(material.diameter {d:g} m), below {JAMMING_WIDTH:g}: real grains jam such an orifice "
                       "with arches (Zuriguel et al. 2005), which the continuum does not form: it discharges "
                       "where real grains may stop")
    return out
