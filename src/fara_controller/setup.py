"""ament_python package fara_controller: the proposed fixed-time law, SMC, NFTSMC and a
computed-torque PD baseline, the controller nodes and fara_control."""


from setuptools import find_packages, setup

package_name = 'fara_controller'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/fara_controller']),
        ('share/fara_controller', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='fara-fxsmc maintainers',
    maintainer_email='maintainers@fara-fxsmc.invalid',
    description='Proposed fixed-time law, SMC, NFTSMC, a computed-torque PD, controller nodes',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'fara_controller = fara_controller.nodes.controller_node:main',
            'proposed = fara_controller.nodes.law_nodes:proposed',
            'smc = fara_controller.nodes.law_nodes:smc',
            'nftsmc = fara_controller.nodes.law_nodes:nftsmc',
            'ctc = fara_controller.nodes.law_nodes:ctc',
            'fara_control = fara_controller.nodes.composed:main',
        ],
    },
)
