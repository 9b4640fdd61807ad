"""ament_python package fara_analysis: bag analysis, Table 3 and the paper's figures, without
ROS."""

from setuptools import find_packages, setup

package_name = 'fara_analysis'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/fara_analysis']),
        ('share/fara_analysis', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='fara-fxsmc maintainers',
    maintainer_email='maintainers@fara-fxsmc.invalid',
    description="Bag analysis: Table 3 and the paper's figures from recorded runs, without ROS",
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'fara_analyze = fara_analysis.command:main',
        ],
    },
)
