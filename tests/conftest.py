import pytest

from exudyn_drive.drive import DriveModel
from exudyn_drive.parameters import load_parameters


@pytest.fixture(scope="session")
def params():
    return load_parameters()


@pytest.fixture(scope="session")
def model(params):
    return DriveModel.build(params)


@pytest.fixture(scope="session")
def exact_model(params):
    """The default drive with point 19 placed exactly at r_P + r_G and gamma from the rotor axis.

    The data file gives point 19 to 0.01 mm, which leaves the mesh geometry of eq. (11) and the
    node positions inconsistent by about 1e-6 m per rad of a rigid turn; tests of exactness use this.
    """
    from dataclasses import replace

    import numpy as np

    g, lay = params.gear, params.layout
    d = g.r_P + g.r_G
    p19 = (lay.point_19[0], lay.rotor_axis_y - d * np.sin(g.gamma), lay.rotor_axis_z - d * np.cos(g.gamma))
    p = replace(params, layout=replace(lay, point_19=p19))
    return DriveModel.build(p)
