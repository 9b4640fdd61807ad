"""A control law for the fara suite in a package of its own: a sliding-mode law with a boundary
layer. ``pip install .`` (or ``colcon build``) makes it a law of every fara command and node."""

from setuptools import setup

setup(
    name='fara_law_boundary_layer',
    version='0.1.0',
    packages=['fara_law_boundary_layer'],
    install_requires=[],  # fara_controller, numba and numpy come with the suite
    description='Boundary-layer sliding-mode control as a law of the fara suite (an example)',
    license='Apache-2.0',
    entry_points={'fara.laws': ['blsmc = fara_law_boundary_layer.blsmc:LAW']},
)
