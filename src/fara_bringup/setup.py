"""ament_python package fara_bringup: the fara CLI (fara run, offline, compare, study),
the launch file and the configuration."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'fara_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/fara_bringup']),
        ('share/fara_bringup', ['package.xml']),
        ('share/fara_bringup/launch', glob('launch/*.launch.py')),
        ('share/fara_bringup/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='fara-fxsmc maintainers',
    maintainer_email='maintainers@fara-fxsmc.invalid',
    description='Bringup: the fara command line, the launch file and the configuration',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'fara_run_watch = fara_bringup.nodes.run_watch:main',
            'fara = fara_bringup.cli:main',
        ],
    },
)
