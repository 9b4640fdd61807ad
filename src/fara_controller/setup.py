"""ament_python package fara_controller: the proposed fixed-time law, SMC, NFTSMC and a
computed-torque PD baseline, the controller nodes and fara_control."""


from pathlib import Path
import re

from setuptools import find_packages, setup

package_name = 'fara_controller'

# One executable per law module of this package (fara_controller/laws/<law>.py declares
# ``LAW = LawSpec(name='<law>', ...)``): the node fara_<law>, its law fixed.
LAW_NAME = re.compile(r"^LAW = LawSpec\(\s*name='(\w+)'", re.M)
laws = sorted(m.group(1) for p in (Path(__file__).parent / package_name / 'laws').glob('*.py')
              if (m := LAW_NAME.search(p.read_text(encoding='utf-8'))))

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
            'fara_controller = fara_controller.nodes.law_nodes:controller_main',
            'fara_control = fara_controller.nodes.composed:main',
            *(f'{law} = fara_controller.nodes.law_nodes:main' for law in laws),
        ],
    },
)
