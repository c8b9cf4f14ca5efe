"""Packages of the one `taskstack` namespace, mapped from the design card's folders."""

from setuptools import find_packages, setup

# import name → folder: the library, the application, the benchmarks.
PACKAGE_DIRS = {
    "taskstack": "tasks",
    "taskstack.server": "server",
    "taskstack.benchmarks": "benchmarks",
}


def _packages() -> list[str]:
    found = []
    for name, folder in PACKAGE_DIRS.items():
        found += [name] + [f"{name}.{sub}" for sub in find_packages(folder)]
    return found


setup(packages=_packages(), package_dir=PACKAGE_DIRS)
