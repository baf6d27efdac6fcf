"""The step controller (timestepping.py) and the local error estimate of BDF2 (stepper.LocalError)."""
import math

import numpy as np
import pytest

from granflow.case import load_case
from granflow.monitors import FieldOutput, StepRecord
from granflow.stepper import LocalError, StepResult
from granflow.timestepping import StepController, StepFailure
from verification import ShearColumn
from granflow.output.table import read_rows


def controller(**kw):
    base = dict(dt=0.01, dt_min=1e-4, dt_max=1.0, growth=1.25, cut=0.5, target_iterations=4)
    base.update(kw)
    return StepController(**base)


def test_iteration_control():
    c = controller()
    c.accepted(0.01, 2)
    assert math.isclose(c.dt, 0.0125)          # easy: grown
    c.accepted(0.0125, 4)
    assert math.isclose(c.dt, 0.0125)          # at the target: held
    c.accepted(0.0125, 8)
    assert math.isclose(c.dt, 0.00625)         # hard: cut by target/iterations
    assert math.isclose(c.rejected_step(0.00625), 0.003125)
    with pytest.raises(StepFailure):
        c.rejected_step(1e-4)


def test_error_control_factor_and_bounds():
    """dt grows or shrinks by 0.9 (tol/E)^(1/3) within [cut, growth]; Newton's count only cuts it."""
    c = controller(error_tolerance=1e-3, growth=2.0)
    c.accepted(0.01, 2, error=1e-3 / 8)
    assert math.isclose(c.dt, 0.01 * 0.9 * 2)             # (tol/E)^(1/3) = 2
    c.accepted(0.01, 2, error=1e-9)
    assert math.isclose(c.dt, 0.02)                       # bounded by growth
    c.accepted(0.01, 2, error=1e-3 / 0.6 ** 3)
    assert math.isclose(c.dt, 0.01 * 0.9 * 0.6)           # (tol/E)^(1/3) = 0.6
    c.accepted(0.01, 2, error=8e-3)
    assert math.isclose(c.dt, 0.005)                      # 0.9 (1/8)^(1/3) = 0.45, bounded by cut
    c.accepted(0.01, 8, error=1e-9)
    assert math.isclose(c.dt, 0.005)                      # Newton's cut wins over the error's growth
    c.accepted(0.01, 3, error=1e-3 / 8)
    assert math.isclose(c.dt, 0.018)                      # at Newton's target the error decides
    assert c.too_inaccurate(2e-3) and not c.too_inaccurate(5e-4) and not c.too_inaccurate(None)
    assert math.isclose(c.rejected_for_error(0.01, 1e-3 / 0.6 ** 3), 0.01 * 0.9 * 0.6)


def test_steps_never_skip_a_field_output(tmp_path):
    """A case whose error control would take 1 s steps with fields every 0.1 s: the controller's dt_max is the
    output interval, so stepping at the largest step writes every output time, each at the first step at
    or past it (never later than one interval)."""
    path = tmp_path / "c.yaml"
    path.write_text("scene: {family: drum}\ntime: {error_tolerance: 1.0e-2, dt_max: 1.0, end_time: 2.0}\n"
                    "output: {interval: 0.1}\n")
    case = load_case(path)
    c = StepController.from_case(case.time, case.output.interval)
    assert c.dt_max == 0.1 and c.dt == case.time.dt_initial
    assert StepController.from_case(case.time).dt_max == 1.0

    class Writer:
        times = []

        def write(self, t):
            self.times.append(t)
    output, t, step = FieldOutput(Writer(), case.output.interval, None), 0.0, 0
    output.write_initial()
    while t < case.time.end_time - 1e-12:
        dt = c.propose(t, case.time.end_time, 0.0, 1.0)
        t, step = t + dt, step + 1
        c.accepted(dt, 2, error=1e-12)                       # the error would let it grow without bound
        output.after_step(StepRecord(StepResult(t, dt, step, 2, 0), 1.0, "rotation", 0.0,
                                     stage_ended=t >= case.time.end_time - 1e-12))
    assert max(c.dt, dt) <= 0.1 + 1e-15
    written, due = np.array(Writer.times), 0.1 * np.arange(21)
    assert len(written) == 21 and np.all(written >= due - 1e-9) and np.all(written < due + 0.1)


def test_local_error_estimate_is_exact_for_a_cubic_in_time(tmp_path):
    """States sampled from w(t) = a + b t + c t^2 + d t^3 at uneven times: the quadratic extrapolation misses
    w(t_n+1) by d (t_n+1 - t_n)(t_n+1 - t_n-1)(t_n+1 - t_n-2), so the estimate is 2/11 of that; for a
    quadratic it is zero (to round-off)."""
    col = ShearColumn(4, 0.3, 1e-4, t_end=1.0, dt=0.1, run_dir=tmp_path / "c")
    m = col.model
    n = m.w.x.array.size
    rng = np.random.default_rng(1)
    a, b, c = rng.uniform(0.1, 0.3, (3, n))
    times = [0.0, 0.07, 0.12, 0.21]                      # t_n-2, t_n-1, t_n, t_n+1
    for d, expected in [(0.0, 0.0), (0.5, 0.5 * (0.21 - 0.12) * (0.21 - 0.07) * 0.21 * 2 / 11)]:
        values = [a + b * t + c * t * t + d * t ** 3 for t in times]
        est = LocalError(m)
        m.w_nm1.x.array[:] = values[0]                   # shifted in as w_n-2 with the step 0.07
        est.shift(times[1] - times[0])
        m.w_nm1.x.array[:], m.w_n.x.array[:], m.w.x.array[:] = values[1], values[2], values[3]
        assert est.ready(2)
        error = est.estimate(times[3] - times[2], times[2] - times[1])
        assert abs(error - expected) < 1e-12 + 1e-9 * expected
        assert est.field == "fines"


def test_error_control_on_a_decaying_diffusion_mode(tmp_path):
    """omega = 0.3 + 0.1 cos(pi z/H) diffusing in a closed column (no percolation) decays over
    tau = H^2/(pi^2 D): with time.error_tolerance the step grows as the mode dies out, and the error of the
    final state against a run with the fixed step tau/160 falls with the tolerance as tol^(2/3) (local
    error control: N ~ tol^(-1/3) steps of error ~ tol), asserted as a ratio in [3, 7] for a 10x tolerance
    (4.6 expected); both runs conserve the fines to 1e-10."""
    H, D = ShearColumn.H, 1e-4
    tau = H * H / (math.pi ** 2 * D)
    t_end = 6 * tau

    def column(name, **kw):
        col = ShearColumn(40, 0.3, D, t_end=t_end, run_dir=tmp_path / name, percolation={"law": "thesis_linear", "K": 0.0},
                          **kw)
        for state in (col.model.w_n, col.model.w_nm1, col.model.w):
            col.model.assign("fines", lambda x: 0.3 + 0.1 * np.cos(np.pi * x[1] / H), state)
        col.mass0 = col.model.integral(col.model.ctx.fields.fines.now)
        assert col.run() == 0
        assert col.fines_mass_error() < 1e-10
        return col

    reference = column("ref", dt=tau / 160).omega().x.array
    errors, steps = [], []
    for tol in (1e-3, 1e-4):
        col = column(f"tol{tol:g}", dt=tau / 100, fixed_dt=False, error_tolerance=tol)
        dts = [float(r["dt"]) for r in read_rows(col.run_dir / "steps.csv")]
        steps.append(len(dts))
        assert max(dts[-5:]) > 4 * max(dts[2:7])        # quiet at the end: longer steps
        errors.append(float(np.max(np.abs(col.omega().x.array - reference))))
    ratio = errors[0] / errors[1]
    print(f"decaying mode: steps {steps}, max errors {errors}, ratio {ratio:.2f}")
    assert 3 <= ratio <= 7
