"""ament_python package fara_observer: USOSMDO (eq 9) disturbance observer and its node."""


from setuptools import find_packages, setup

package_name = 'fara_observer'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/fara_observer']),
        ('share/fara_observer', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='fara-fxsmc maintainers',
    maintainer_email='maintainers@fara-fxsmc.invalid',
    description='USOSMDO (eq 9) disturbance observer and its node',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'fara_observer = fara_observer.nodes.observer_node:main',
        ],
    },
)
