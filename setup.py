"""ament_python package setup for inverse_dynamics_learner (also pip-installable)."""

from glob import glob
from pathlib import Path

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py

package_name = 'inverse_dynamics_learner'
#: Shipped twice: in share/<pkg>/config/ (colcon, ROS launch) and as package data
#: inverse_dynamics_learner/config/ (found by inverse_dynamics_learner.resources after any
#: pip install, also --target and wheels, where share/ may be elsewhere or missing).
CONFIG_FILES = sorted(glob('config/*.yaml') + glob('config/*.urdf'))


class BuildPyWithConfig(build_py):
    """build_py that also copies config/*.yaml and config/*.urdf into the package."""

    def run(self):
        """Build the modules, then add the config files as package data."""
        super().run()
        target = Path(self.build_lib) / package_name / 'config'
        self.mkpath(str(target))
        for source in CONFIG_FILES:
            self.copy_file(source, str(target / Path(source).name))


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/config', CONFIG_FILES),
    ],
    package_data={'sim_node': ['data/*'], 'inverse_dynamics_learner': ['data/*']},
    include_package_data=True,
    cmdclass={'build_py': BuildPyWithConfig},
    python_requires='>=3.11',
    install_requires=[
        'numpy>=1.26',
        'scipy>=1.11',
        'pin>=2.7',
        'mcap>=1.1',
        'mcap-ros2-support>=0.5',
        'rosbags>=0.10',
        'matplotlib>=3.7',
        'ruamel.yaml>=0.17',
        'zstandard',
        'lz4',
        'numba>=0.59',
        'threadpoolctl>=3.1',
    ],
    extras_require={'test': ['pytest>=7', 'ruff>=0.4']},
    zip_safe=True,
    maintainer='Inverse dynamics learner maintainers',
    maintainer_email='maintainers@example.com',
    description='Online inverse-dynamics learning with sparse online Gaussian processes.',
    license='BSD-3-Clause',
    entry_points={
        'console_scripts': [
            'invdyn = sim_node.cli:main',
            'puma_sim = sim_node.puma_sim_node:main',
            'controller = sim_node.controller_node:main',
            'learner = inverse_dynamics_learner.learner_node:main',
            'graph = sim_node.graph_node:main',
        ],
    },
)
