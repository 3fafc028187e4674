"""Install the pure-Python library of the package (catkin_python_setup)."""
from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=[
        'lab3_0036465831',
        'lab3_0036465831.core',
        'lab3_0036465831.reporting',
        'lab3_0036465831.ros_io',
        'lab3_0036465831.standins',
        'lab3_0036465831.standins.fer',
        'lab3_0036465831.standins.stage',
    ],
    package_dir={'': 'src'},
))
