"""ament_python package fara_studies: the offline closed loop and the studies, without ROS."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'fara_studies'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/fara_studies']),
        ('share/fara_studies', ['package.xml']),
        ('share/fara_studies/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='fara-fxsmc maintainers',
    maintainer_email='maintainers@fara-fxsmc.invalid',
    description='The offline closed loop and the studies of the paper\'s claims, without ROS',
    license='Apache-2.0',
)
