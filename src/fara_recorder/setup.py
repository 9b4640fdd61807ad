"""ament_python package fara_recorder: records the suite's topics into a rosbag2 bag (MCAP)."""

from setuptools import find_packages, setup

package_name = 'fara_recorder'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/fara_recorder']),
        ('share/fara_recorder', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='fara-fxsmc maintainers',
    maintainer_email='maintainers@fara-fxsmc.invalid',
    description="Records the suite's topics into a rosbag2 bag (MCAP storage)",
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'fara_recorder = fara_recorder.nodes.recorder_node:main',
        ],
    },
)
