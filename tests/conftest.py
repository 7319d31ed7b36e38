import pytest

from exudyn_drive.drive import DriveModel
from exudyn_drive.parameters import load_parameters


@pytest.fixture(scope="session")
def params():
    return load_parameters()


@pytest.fixture(scope="session")
def model(params):
    return DriveModel.build(params)
