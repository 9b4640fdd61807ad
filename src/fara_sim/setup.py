"""ament_python package fara_sim: the simulated Samsung FARA-AT2 arm (friction, disturbance,
encoders, integrator) and the plant node."""

from setuptools import find_packages, setup

package_name = 'fara_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/fara_sim']),
        ('share/fara_sim', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='fara-fxsmc maintainers',
    maintainer_email='maintainers@fara-fxsmc.invalid',
    description='Simulated Samsung FARA-AT2 arm (Pinocchio): friction, disturbance, encoders, '
                'integrator, plant node',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'fara_plant = fara_sim.nodes.plant_node:main',
        ],
    },
)
