"""Install the pure-Python library of the package (catkin_python_setup)."""
from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=['lab3_0036465831'],
    package_dir={'': 'src'},
))
