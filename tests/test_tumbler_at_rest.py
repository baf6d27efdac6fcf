"""A tumbler at rest (`operation.rotation_speed: 0`) has no speed of its own, so L1's reinitialisation speed
gamma_r takes the grains' fall speed sqrt(g d) (physics/interface.reinit_speed). With the scene's speed,
2|omega|R = 0, the level set kept no profile: the default drum at rest failed at 1.3-1.7 s, its largest
residual in phi at the wall's contact line (this 9 mm mesh: at 1.84 s). End to end through the CLI: the bed
stays at rest, its surface resolved, phi bounded and int phi conserved."""
import json
import math

import numpy as np

from conftest import CASES, run_cli
from test_run_cli import last_fields
from granflow.output.table import read_rows

END = 6.0            # s: three times the failure's time
MESH = 0.009         # m


def test_a_drum_at_rest_keeps_its_bed(tmp_path):
    out = tmp_path / "rest"
    run_cli(["run", CASES / "drum.yaml", "--out", out, "--quiet", "--set", "operation.rotation_speed=0",
             "--set", f"scene.mesh.size={MESH}", "--set", f"time.end_time={END}"], cwd=tmp_path)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["time"] == END
    assert abs(summary["granular_volume"]["relative_error"]) < 1e-10
    speeds = [float(r["max_speed"]) for r in read_rows(out / "steps.csv")]
    # at rest: nothing moves faster than 1 % of the free-fall speed over the drum's radius, sqrt(g R)
    assert max(speeds) < 0.01 * math.sqrt(9.81 * 0.1)
    phi = np.array(list(last_fields(out)["phi"].values()))
    assert phi.min() > -0.01 and phi.max() < 1.01
    spread = float(read_rows(out / "tumbler.csv")[-1]["interface_spread"])
    assert abs(spread - 1) < 0.1                 # the surface keeps L1's equilibrium profile
