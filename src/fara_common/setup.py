"""ament_python package fara_common: what every fara node needs (model, reference, parameters,
ROS binding, messages, topics, errors), without the simulator."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'fara_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed', 'urdf/*.urdf']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/fara_common']),
        ('share/fara_common', ['package.xml']),
        ('share/fara_common/urdf', glob('fara_common/urdf/*.urdf')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='fara-fxsmc maintainers',
    maintainer_email='maintainers@fara-fxsmc.invalid',
    description='FARA-AT2 model, reference, declared parameters and ROS helpers shared by the '
                'fara nodes',
    license='Apache-2.0',
)
