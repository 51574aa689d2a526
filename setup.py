"""ament_python package setup for seat_twin.

The version lives in one place, ``package.xml``; this file and ``seat_twin.__version__`` read it.
On a ROS 2 install ``colcon build`` uses this file as is; on a bare machine ``pip install -e .``
does (see ``scripts/bootstrap.sh``).
"""
import re
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = 'seat_twin'
HERE = Path(__file__).resolve().parent
VERSION = re.search(r'<version>([^<]+)</version>', (HERE / 'package.xml').read_text()).group(1)

NODES = ['excitation', 'twin', 'seat', 'constraints']

setup(
    name=PACKAGE,
    version=VERSION,
    packages=find_packages(exclude=['test', 'test.*', 'bench']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', sorted(glob('config/*.yaml'))),
        ('share/' + PACKAGE + '/bags', ['bags/README.md']),
    ] + [
        # each bundled recording is a rosbag2 directory (metadata.yaml + .mcap)
        ('share/' + PACKAGE + '/' + bag, sorted(glob(bag + '/*')))
        for bag in sorted(glob('bags/*')) if Path(bag).is_dir()
    ],
    # Tables kept as data beside the code (read by path, so not zip-safe).
    package_data={'seat_twin': ['*/data/*.csv', '*/data/*.json', '*/data/*.yaml']},
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='seat_twin developers',
    maintainer_email='seat-twin@example.org',
    description='Digital twin of a fore-and-aft seat-suspension vibration test rig',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'seat-twin = seat_twin.cli.main:main',
        ] + [f'{node} = seat_twin.nodes.{node}:main' for node in NODES],
    },
)
