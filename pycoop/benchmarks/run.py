"""``pycoop bench``: where the time goes, measured in one run against named baselines.

Figures are medians over repeats (this machine is shared and noisy); ratios are taken within the
same run. :func:`run_benchmarks` gathers, into one JSON-ready dict:

- the planar seed's figures at the top level (:mod:`pycoop.benchmarks.planar`), with one kernel
  call from Python and many states in one call (:mod:`pycoop.benchmarks.binding`);
- with ``spatial``, under ``"spatial"``, the two UR5s' figures (:mod:`pycoop.benchmarks.spatial`;
  its model is generated into the cache on first use, which needs CasADi and about a minute) and,
  under ``"spatial"]["experiment"``, the built-in dual-ur5 run (:mod:`pycoop.benchmarks.experiment`);
- under ``"work_precision"``, each integrator's error beside its cost
  (:func:`pycoop.benchmarks.work_precision.bench_section`).
"""
from ..errors import ScenarioError
from ..model import Model
from .binding import binding_and_batch, spatial_binding_and_batch
from .engines import available
from .experiment import experiment_benchmarks
from .planar import planar_benchmarks
from .scenarios import PLANAR, planar_inputs
from .spatial import spatial_benchmarks
from .work_precision import bench_section

__all__ = ["run_benchmarks"]


def _casadi_importable():
    try:
        import casadi  # noqa: F401
        return True
    except ImportError:
        return False


def run_benchmarks(repeats=7, spatial=True):
    """Dict of figures (ns unless the key says ms), with what each is compared with.

    Parameters
    ----------
    repeats : int
        Repeats per figure (the median is taken).
    spatial : bool
        Also measure the spatial model (two UR5s) into ``"spatial"``; where its model is not in
        the cache and CasADi is missing, the reason goes to ``skipped["spatial"]`` instead.
    """
    out = planar_benchmarks(repeats)
    model = Model(PLANAR)
    out.update(binding_and_batch(model, planar_inputs(model), out, repeats))
    if spatial:
        try:
            out["spatial"] = spatial_benchmarks(repeats=repeats)
            out["spatial"]["experiment"] = experiment_benchmarks(repeats=min(repeats, 3))
        except ScenarioError as exc:
            if _casadi_importable():
                raise
            out["skipped"]["spatial"] = str(exc)  # its model is not cached and cannot be generated
    if "spatial" in out:
        out["spatial"].update(spatial_binding_and_batch(repeats))
    out["work_precision"] = bench_section(repeats, spatial="spatial" in out, mujoco=available()["mujoco"] is None)
    return out
