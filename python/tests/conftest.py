"""Shared by the sphfsi tests. ctest sets PYTHONPATH, SPHFSI_FSI_RUN and SPHFSI_SCENES_DIR
(python/CMakeLists.txt); run by hand, the defaults are the source tree's and build/'s."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def pytest_configure(config):
    config.addinivalue_line("markers", "validation: seconds of simulated time (ctest -L validation)")


@pytest.fixture
def scenes_dir():
    return pathlib.Path(os.environ.get("SPHFSI_SCENES_DIR", ROOT / "demos" / "scenes"))


@pytest.fixture
def fsi_run():
    given = os.environ.get("SPHFSI_FSI_RUN")
    path = pathlib.Path(given or ROOT / "build" / "fsi" / "fsi-run")
    if not path.exists():
        # Under ctest a missing fsi-run is a failure, not a reason to skip the comparison.
        if given:
            pytest.fail(f"SPHFSI_FSI_RUN={given} does not exist")
        pytest.skip(f"fsi-run not built ({path})")
    return path


@pytest.fixture
def tank():
    """A small quasi-2D tank (periodic along y) of water at rest, built through the API:
    tank(depth=0.1) -> World, dx = 5 mm, one thread."""
    import sphfsi

    def make(depth=0.1, width=0.1, c0=10.0):
        wd = sphfsi.WorldDef()
        wd.fluid.c0 = c0
        wd.solver.dx = 0.005
        wd.solver.artificial_viscosity = 0.1
        wd.solver.shepard_every = 20
        wd.solver.threads = 1
        # Wall markers reach one kernel support (2.4 dx) outside the tank; y is the period.
        wd.solver.domain = sphfsi.Domain(lo=(-0.03, 0, -0.03), hi=(width + 0.03, 0.03, depth + 0.05),
                                         periodic=(False, True, False))
        w = sphfsi.World(wd)
        w.add_fluid(name="water", lo=(0, 0, 0), hi=(width, 0.03, depth))
        w.add_wall(name="tank", type="tank", lo=(0, 0, 0), hi=(width, 0.03, depth + 0.02))
        return w

    return make
