"""Shared fixtures for the partgrasp module tests.

The module is used from the build tree: CTest sets PYTHONPATH to <build>/bindings/python.
Building a dataset is the slow part, so one small one (image_size 128) serves every test.
"""

import pytest

import partgrasp


@pytest.fixture(scope="session")
def small_params():
    params = partgrasp.params("P1")
    params.image_size = 128
    return params


@pytest.fixture(scope="session")
def builtin_dataset(small_params):
    return partgrasp.build_dataset("builtin", small_params)


@pytest.fixture(scope="session")
def mug():
    return partgrasp.load("builtin:mug")
